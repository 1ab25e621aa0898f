# The whole task (scorbot_drake/task/schedule.py): the incline scenario (a plane at 15 deg), starting 20 mm above the
# path's first point along the surface normal, in free space, held there for 2 s; the approach at
# a mean 10 mm/s (its last 2 mm thirty times slower, to 1 mm below the surface: a guarded move),
# the touchdown guarded at 1 N, the laps, then lambda_d ramped down and a lift-off of 20 mm along
# the normal.
name: touchdown_incline
base: incline

task:
  approach_height: 0.02    # [m]
  approach_hold: 2.0       # [s] held there first, the networks learning to hold the arm
  approach_speed: 0.01     # [m/s]
  touchdown_force: 1.0     # [N]
  retract_height: 0.02     # [m]
