# A ball: a compliant sphere of radius 8 cm lying on the table at (0.35, 0). A figure-eight over
# its top (a 1:2 Lissajous of 3 x 2 cm in the horizontal chart from above), a closed path that
# lies in no plane. The surface normal leaves the arm's pitch plane off y = 0, so the tool is held
# at a fixed pitch (straight down) and ends in a ball tip whose centre (point D) runs on the
# sphere of radius 8 cm + the tip's radius. 12 s a lap, two laps, 10 N along the normal. The
# tuned preset's gains (base).
name: ball
base: tuned

surface: !Sphere
  center: [0.35, 0.0, 0.08]
  radius: 0.08
  resolution_hint: 0.004
  hydroelastic_modulus: 5.0e+7    # stiffer than the table: the ball tip's small contact sinks less

tip: !Ball
  radius: 0.01

task:
  path: !FigureEight
    center: [0.0, 0.0]            # (u, v): horizontal offsets from the centre
    amplitude: [0.03, 0.02]
  lap_period: 12.0
  laps: 2.0
  tool: fixed_pitch
  tool_pitch: -90.0

# Stiffer position gains than the tuned preset's: with K_D = 10, Lambda = 1 the tip strays 6.8 mm
# RMS from the path over the ball (measured), with K_D = 20, Lambda = 5 about 1.5 mm.
controller:
  Lambda: [5.0, 5.0, 5.0, 5.0]
  K_D: [20.0, 20.0, 20.0, 20.0, 20.0]
