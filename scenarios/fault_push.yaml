# A fault: an upward push of 60 N on the wrist for 0.2 s at t = 2 s lifts the tool off the table
# (the sensor, beyond the wrist, reads the contact alone) for some 30 ms; the force integral
# brings it back down. Otherwise the tuned preset. (A push of 100 N, 80 ms in the air, is not
# ridden through yet: the weights grow and the joints saturate after the landing.)
name: fault_push

faults:
  push_force: 60.0
  push_start: 2.0
  push_duration: 0.2

controller:
  Lambda: [1.0, 1.0, 1.0, 1.0]
  K_D: [10.0, 10.0, 10.0, 10.0, 10.0]
  K_F: 3.0
  K_I: 100.0
  neural:
    inputs: paper
    hidden: [15, 15, 15, 15, 9]
    seed: 0
    F_W: 20.0
    k_W: 0.1
