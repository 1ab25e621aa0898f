# A square with rounded corners on the table: 8 cm sides centred at (0.35, 0), corners blended
# over 1 cm (G2: the curvature is continuous, so the joint accelerations are), run at 3 cm/s
# (the paper circle's speed), two laps, with the tuned preset's gains (base).
name: table_square
base: tuned

task:
  path: !Polyline
    waypoints: [[0.31, -0.04], [0.39, -0.04], [0.39, 0.04], [0.31, 0.04]]
    blend_radius: 0.01
    speed: 0.03
  laps: 2.0
  ramp_time: 1.0
