# A fault: an upward push of 100 N on the wrist for 0.2 s at t = 2 s lifts the tool off the table
# for the whole 0.2 s (the sensor, beyond the wrist, reads the contact alone). The tuned preset's
# anti-windup (K_I_limit) keeps the force integral from winding up meanwhile; without it the
# landing saturates the joints and the weights grow to 85. Otherwise the tuned preset.
name: fault_push

faults:
  push_force: 100.0
  push_start: 2.0
  push_duration: 0.2

controller:
  Lambda: [1.0, 1.0, 1.0, 1.0]
  K_D: [10.0, 10.0, 10.0, 10.0, 10.0]
  K_F: 3.0
  K_I: 100.0
  K_I_limit: 40.0
  neural:
    inputs: paper
    hidden: [15, 15, 15, 15, 9]
    seed: 0
    F_W: 20.0
    k_W: 0.1
