# A fault of the world: at t = 2 s the table turns rougher, mu = 0.35 instead of 0.2 (the
# controller knows no mu: nu = -J_b^T F_E cancels the measured friction wrench).
# Otherwise the tuned preset (base).
name: fault_mu035
base: tuned

faults:
  mu_change: 0.35
  mu_change_time: 2.0
