# The tuned preset (ours, not the paper's): what a control engineer adds to the paper's law.
# - Force integral action K_I: the paper's law leaves the part of f along J_h^T (the arm's weight
#   pressing on the table) unlearned, and (P-29) bounds the force error by it over (K_F + 1):
#   several newtons on this model. The integral removes that steady error (about 25 N of it along
#   J_h); K_I_limit clamps it at 40 N against windup when the contact is lost (it never binds in
#   the nominal run).
# - Larger K_D and F_W: faster learning and a stiffer loop; Lambda stays at the paper's 1 so that
#   eps_s = RMS ||L s|| is comparable with the paper's figure.
# Everything else is the paper preset (scenarios/paper.yaml and the defaults).
name: tuned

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

# neural_force (ours): with the force integral above, the paper preset's force-learning rate
# F_W k_lambda = 4 x 5 = 20 makes the force loop unstable (measured: the run stops on
# checks.max_force within 0.2 s of the ramp); 20 x 0.25 = 5 holds (eps_lambda 0.201 N).
  neural_force:
    k_lambda: 0.25

# rbf and two_layer (scorbot_drake/compensators.py): the learning gains 5 x their paper-preset
# defaults, as for the neural networks above (F_W 4 -> 20). Measured on this preset over the
# whole task: eps_s falls about as 1 / gain (rbf F_W 10 / 25 / 50: 0.0058 / 0.0028 / 0.0017 rad/s;
# two_layer F 10 / 25 / 50: 0.0155 / 0.0077 / 0.0044), the force error stays at 0.20-0.21 N.
  rbf:
    F_W: 50.0
  two_layer:
    F: 50.0
    G: 5.0
