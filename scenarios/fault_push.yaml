# A fault: an upward push of 100 N on the wrist for 0.2 s at t = 2 s lifts the tool off the table
# for the whole 0.2 s (the sensor, beyond the wrist, reads the contact alone). The tuned preset's
# anti-windup (K_I_limit) keeps the force integral from winding up meanwhile; without it the
# landing saturates the joints and the weights grow to 85. Otherwise the tuned preset (base).
name: fault_push
base: tuned

faults:
  push_force: 100.0
  push_start: 2.0
  push_duration: 0.2

# The landing after the push is hard on the stiff table (a 1.9 kN spike, above 100 N for 7 ms):
# what this scenario studies, so the run's force checks are raised above it.
checks:
  max_force: 5000.0
  max_force_error: 5000.0
