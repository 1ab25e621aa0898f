# A fault: 0.5 kg is added to the tool at its tip at t = 2 s (beyond the F/T sensor, which was
# tared without it: the measured force drops by the weight, 4.9 N, until the loop has pressed
# that much harder). Otherwise the tuned preset (base).
name: fault_payload
base: tuned

faults:
  payload_mass: 0.5
  payload_time: 2.0
