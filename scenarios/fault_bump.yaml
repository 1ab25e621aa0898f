# A fault of the world: a 5 mm bump across the table, a ramp rising from x = 0.31 m to 5 mm at
# x = 0.33 m and a drop back there. On the first lap the pad meets the drop from the far side at
# t = 3.3 s (a 5 mm step up) and goes down the ramp at t = 4.8 s; it comes back up the ramp at
# t = 6.3 s and falls off the step at t = 7.5 s. The controller's constraint still says z = 0.
# Otherwise the tuned preset (base).
name: fault_bump
base: tuned

faults:
  bump_height: 0.005
  bump_x: 0.31
  bump_length: 0.02
