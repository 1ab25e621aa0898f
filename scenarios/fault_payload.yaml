# A fault: 0.5 kg is added to the tool at its tip at t = 2 s (beyond the F/T sensor, which was
# tared without it: the measured force drops by the weight, 4.9 N, until the loop has pressed
# that much harder). Otherwise the tuned preset.
name: fault_payload

faults:
  payload_mass: 0.5
  payload_time: 2.0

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
