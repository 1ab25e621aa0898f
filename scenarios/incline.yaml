# An incline: a compliant plane tilted 15 deg about the world y axis, rising away from the arm,
# its fall line in the vertical plane y = 0 through the base axis. The tool is held normal to it
# (pitched 15 deg outward from straight down) while the flat pad runs 5 cm up and down the fall
# line, back and forth once per 10 s lap, two laps, at 10 N along the plane's normal. The
# tuned preset's gains (base).
name: incline
base: tuned

surface: !Plane
  point: [0.35, 0.0, 0.03]        # the origin of (u, v) on the plane
  normal: [-0.2588190451, 0.0, 0.9659258263]   # (-sin 15 deg, 0, cos 15 deg)
  size: [0.3, 0.3]
  thickness: 0.05

task:
  path: !Oscillation
    center: [0.0, 0.0]            # (u, v): u runs up the fall line, away from the arm
    direction: [1.0, 0.0]
    amplitude: 0.05
  lap_period: 10.0
  laps: 2.0
  tool: normal
