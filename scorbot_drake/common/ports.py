"""The packed port layouts that cross layers: what the sensor, the reference and the controller
put on their wires, defined once below all of them (common/layout.py's Layout).

- READING (13): the sensor's `reading`, the controller's `sensor_reading` input: lambda (the
  normal force, positive pressing), F_E (the rest of the end-effector wrench in the tool frame,
  [moment; force]) and wrench_D_W (the tared wrench at D in the world frame, [moment; force]).
- REFERENCE (28): the reference's `samples`, the controller's `reference` input: theta1d and its
  two derivatives (4 each), lambda_d (1), q_d, qdot_d, qddot_d (5 each).
- DIAGNOSTICS (46): the controller's packed `diagnostics` output, the first slice of which
  (actuation) the plant reads; each field is also an output port of its own.
"""

from __future__ import annotations

from .arm import N1, NUM_JOINTS
from .layout import Layout

READING = Layout(("lambda", 1), ("F_E", 6), ("wrench_D_W", 6))
"""The signals of the packed `reading` (13): what the controller's `sensor_reading` port reads."""

REFERENCE = Layout(
    ("theta1d", N1),
    ("theta1d_dot", N1),
    ("theta1d_ddot", N1),
    ("lambda_d", 1),
    ("q_d", NUM_JOINTS),
    ("qdot_d", NUM_JOINTS),
    ("qddot_d", NUM_JOINTS),
)
"""The reference's packed output `samples` (28): what the controller's `reference` port reads."""

DIAGNOSTICS = Layout(
    ("actuation", NUM_JOINTS),
    ("e", N1),
    ("s", N1),
    ("L_s", NUM_JOINTS),
    ("L_s_norm", 1),
    ("f_hat", NUM_JOINTS),
    ("u_PD", NUM_JOINTS),
    ("u_F", NUM_JOINTS),
    ("nu", NUM_JOINTS),
    ("lambda_err", 1),
    ("saturated", NUM_JOINTS),
    ("sensor_fault", 1),
)
"""The signals of the controller's packed `diagnostics` output (46); each is also an output port."""
