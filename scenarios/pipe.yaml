# A pipe: a compliant horizontal cylinder of radius 6 cm lying on the table, its axis along y
# (perpendicular to the vertical plane y = 0 through the base axis). The flat pad, held normal to
# the surface, runs an arc over the top in that plane, 25 deg either side of the top (the tool
# turning by 50 deg), back and forth once per 10 s lap, two laps, at 10 N. The tuned preset's
# gains (base).
name: pipe
base: tuned

surface: !Cylinder
  point: [0.33, 0.0, 0.06]        # on the axis; u = 0 here
  axis: [0.0, 1.0, 0.0]
  radius: 0.06
  length: 0.3
  resolution_hint: 0.005

task:
  path: !Oscillation
    center: [0.0, 0.0]            # (u, v): v is the arc length from the top, towards +x
    direction: [0.0, 1.0]
    amplitude: 0.02618            # 0.06 m x 25 deg
  lap_period: 10.0
  laps: 2.0
  tool: normal

# Stiffer position gains than the tuned preset's. A flat pad pressed on a convex surface is
# tilted by a tangential error delta by delta / R, and its force (along the pad's normal) then
# pushes on along the surface by lambda delta / R: a quasi-static loop of gain
# lambda / (R k_t), k_t ~ K_D Lambda / l^2 the position loop's stiffness at the tip (l ~ 0.3 m
# from the joints). With the tuned K_D = 10, Lambda = 1 at lambda = 10 N, R = 0.06 m the gain is
# about 1.5: the pad rolls off its path (11 mm, measured). K_D = 20, Lambda = 5 bring it to about
# 0.15 (1.1 mm RMS measured).
controller:
  Lambda: [5.0, 5.0, 5.0, 5.0]
  K_D: [20.0, 20.0, 20.0, 20.0, 20.0]
