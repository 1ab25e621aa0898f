# The paper preset: P. Gierlak, ICAISC 2012, on the SCORBOT-ER 4pc model of SPEC sections 1, 2, 6.
# Every key is optional; a missing key keeps the default of scorbot_drake/scenario.py.
name: paper

# Drake's MultibodyPlantConfig: a discrete plant at 1 ms, hydroelastic contact, 'lagged'
# (Hunt-Crossley dissipation; SAP with a relaxation time chatters on the flat pad).
plant:
  time_step: 0.001
  contact_model: hydroelastic
  discrete_contact_approximation: lagged

# Drake's SimulatorConfig, for the controllers' continuous state between plant steps: one
# explicit Euler step per plant step (the weights move slowly: against runge_kutta2 the paper
# run's eps_s and eps_lambda agree to 5 digits, and each step costs one derivative evaluation,
# not two).
simulator:
  integration_scheme: explicit_euler
  max_step_size: 0.001
  use_error_control: false

gravity: [0.0, 0.0, -9.81]

robot:
  urdf: package://scorbot_drake/models/scorbot.urdf
  initial_q: [0.0, -0.0646, -0.9669, -0.5393, 0.0]

# Plant truth, unknown to the neural controller: tau_f = b qdot + F_c tanh(qdot / v_s).
joint_friction:
  viscous: [0.6, 0.8, 0.6, 0.15, 0.1]    # b [N m s/rad]
  coulomb: [0.4, 0.6, 0.4, 0.12, 0.08]   # F_c [N m]
  stribeck_velocity: 0.01                # v_s [rad/s]

# Bounded disturbance tau_d(t), a sum of sinusoids; none in the paper task. Example term:
#   sinusoids: [{joint: 1, amplitude: 0.5, frequency: 2.0, phase: 0.0}]
disturbance:
  sinusoids: []

table:
  top_z: 0.0
  center_xy: [0.3, 0.0]
  size_xy: [0.8, 0.8]
  thickness: 0.05
  hydroelastic_modulus: 1.0e+7   # [Pa]; the pad sinks about 62 um at 10 N
  mu: 0.2                        # Coulomb, static and dynamic, on table and tip
  hunt_crossley_dissipation: 10.0
  relaxation_time: 0.0

tip: !Pad
  hunt_crossley_dissipation: 10.0
  relaxation_time: 0.0

sensor:
  force_noise_std: 0.0
  torque_noise_std: 0.0
  cutoff_frequency: 0.0
  seed: 0

# The reference task (SPEC section 6): two counter-clockwise laps of a circle on the table,
# starting at (0.40, 0.0), with a quintic path-speed ramp, a roll sinusoid and a force ramp.
task:
  path: !Circle
    center: [0.35, 0.0]
    radius: 0.05
  force_profile: !RampHold
    force: 10.0           # lambda_d [N]
    ramp_time: 1.0        # [s]
  laps: 2.0
  lap_period: 10.0        # 2 pi / omega [s]
  ramp_time: 1.0          # [s]
  roll_amplitude: 0.5     # q5d = 0.5 sin(psi) [rad]

# The hybrid law (P-17) and the neural compensator (P-18, P-19, P-23): the paper's gains.
controller:
  Lambda: [1.0, 1.0, 1.0, 1.0]
  K_D: [1.0, 1.0, 1.0, 1.0, 1.0]
  K_F: 3.0
  K_I: 0.0                 # no force integral in the paper
  saturate: true           # at the effort limits 0.106 N m x gear ratio
  neural:
    inputs: paper          # 11, 10, 10, 12, 4 inputs with the constant 1
    hidden: [15, 15, 15, 15, 9]
    seed: 0
    F_W: 4.0
    k_W: 0.1
  # The model-based comparison (SPEC section 5); the paper gives neither Gamma nor the start.
  adaptive:
    Gamma: 1.0
    initial_fraction: 0.5   # a_hat(0) = 0.5 x the true parameters
  # Ours, past the paper: the force-aware learning signal r = L s - k_lambda J_h^T lambda_err,
  # at the value of each compensator's measured stable range that this preset's gains do best
  # with (docs/compensators.md; the defaults hold on the tuned preset too).
  rbf_force:
    k_lambda: 0.5
  two_layer_force:
    k_lambda: 1.0

log_period: 0.0            # every plant step (1 ms)
