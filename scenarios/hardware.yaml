# The paper preset as the controller would run on the arm (scorbot_drake/station/sampling.py): sampled
# at 1 kHz, on encoder counts (SPEC section 1) with the velocity from the backward difference of
# two samples low-passed at 30 Hz, the F/T sensor with noise and a 200 Hz low-pass, and the
# torque applied one sample late. `benchmarks/hardware_rates.py` varies the rate down to 100 Hz.
name: hardware

hardware:
  control_period: 0.001
  counts_per_degree: [141.89, 113.51, 113.51, 27.90, 27.90]
  velocity_cutoff: 30.0

sensor:
  force_noise_std: 0.05
  torque_noise_std: 0.002
  cutoff_frequency: 200.0
  seed: 0
