# A fault of the world: at t = 2 s the table turns rougher, mu = 0.35 instead of 0.2 (the
# controller knows no mu: nu = -J_b^T F_E cancels the measured friction wrench).
# Otherwise the tuned preset.
name: fault_mu035

faults:
  mu_change: 0.35
  mu_change_time: 2.0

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
