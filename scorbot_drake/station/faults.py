"""Faults of the world for the robustness studies, as Drake systems (all off by default).

`ToolPush`: an upward force on the wrist (the roll flange, before the F/T sensor, so that the
sensor reads the contact alone, as a hand lifting the arm would) over a window of time, on the
plant's applied spatial force input: it lifts the tool off the table when it beats the pressing
(a loss of contact for the controller to ride through). The sensor's dropout lives with the sensor
(scorbot_drake/station/sensors.py), the controller's policy for it with the law (control/hybrid.py).

`scheduled_changes`: changes of the world at a time of the run, applied by `simulate` between
two steps: the table's friction coefficient (the geometries' proximity properties replaced in
the SceneGraph's context), and a payload (a point mass at the tip D, on the tool beyond the sensor) changes the
tool's spatial inertia in the plant's context. The sensor was tared without it, so, as a real
one, it then reads the payload's weight as a force: the loop holds the measured lambda at
lambda_d and the table sees lambda_d plus the weight's share.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.framework import LeafSystem

from ..common.arm import FLANGE_BODY, TOOL_BODY, TOOL_TIP_FRAME
from ..common.checks import (
    between,
    check_finite,
    config,
    finite,
    nonneg,
    positive,
    require,
)


@config
class FaultsConfig:
    """Faults of the world the closed loop must ride through (all off by default)."""

    push_force: float = 0.0
    """An upward force on the wrist [N], before the F/T sensor (a loss of contact when it beats
    the pressing) ..."""
    push_start: float = 0.0
    """... from this time [s] ..."""
    push_duration: float = 0.0
    """... for this long [s]."""
    payload_mass: float = 0.0
    """A point mass [kg] added to the tool at its tip D (beyond the F/T sensor, which was tared
    without it) ..."""
    payload_time: float = 0.0
    """... at this time [s] of the run."""
    bump_height: float = 0.0
    """A bump on the table [m] (0: none): a ramp rising by this much ..."""
    bump_x: float = 0.37
    """... from x = bump_x [m] (across the whole table in y) ..."""
    bump_length: float = 0.02
    """... over this length along x [m], then a drop back to the table."""
    mu_change: float = 0.0
    """A new friction coefficient of the table and tip (0: none) ..."""
    mu_change_time: float = 0.0
    """... from this time [s] of the run."""

    def check(self, key: str = "faults") -> None:
        for name in ("push_force", "push_start", "push_duration", "payload_mass", "payload_time", "mu_change_time"):
            nonneg(getattr(self, name), f"{key}.{name}")
        between(self.bump_height, f"{key}.bump_height", 0, 0.02, "m")
        check_finite(self.bump_x, f"{key}.bump_x")
        positive(self.bump_length, f"{key}.bump_length")
        require(finite(self.mu_change) and 0 <= self.mu_change <= 2, f"{key}.mu_change", "0 (none) or mu <= 2",
                self.mu_change)


class ToolPush(LeafSystem):
    """Output `spatial_forces`: [F] with F = (0, 0, push_force), world frame, at the roll
    flange's origin, while push_start <= t < push_start + push_duration; none outside it."""

    def __init__(self, plant, config: FaultsConfig):
        super().__init__()
        flange = plant.GetBodyByName(FLANGE_BODY)
        self._force = ExternallyAppliedSpatialForce()
        self._force.body_index = flange.index()
        self._force.p_BoBq_B = np.zeros(3)
        self._force.F_Bq_W = SpatialForce(np.zeros(3), np.array([0.0, 0.0, float(config.push_force)]))
        self._window = (float(config.push_start), float(config.push_start + config.push_duration))
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._Calc,
            prerequisites_of_calc={self.time_ticket()},
        )

    def active(self, t: float) -> bool:
        return self._window[0] <= t < self._window[1]

    def _Calc(self, context, output):
        output.set_value([self._force] if self.active(context.get_time()) else [])


def add_payload(plant, root_context, mass: float) -> None:
    """Adds a point mass at the tip D to the tool's spatial inertia in the plant's context."""
    context = plant.GetMyMutableContextFromRoot(root_context)
    tool = plant.GetBodyByName(TOOL_BODY)
    p_BoD = plant.GetFrameByName(TOOL_TIP_FRAME).GetFixedPoseInBodyFrame().translation()
    M = tool.CalcSpatialInertiaInBodyFrame(context)
    M += SpatialInertia(float(mass), p_BoD, UnitInertia.PointMass(p_BoD))  # about Bo
    tool.SetSpatialInertiaInBodyFrame(context, M)


def change_mu(station, root_context, scenario, mu: float) -> None:
    """Gives the table and the tip the friction coefficient mu from now on, by replacing their
    proximity properties in the SceneGraph's context (the model keeps the scenario's)."""
    import copy

    from pydrake.geometry import RoleAssign

    from ..model.world import table_properties, tip_properties

    changed = copy.deepcopy(scenario)
    changed.table.mu = float(mu)
    plant, scene_graph = station.plant, station.world.scene_graph
    context = scene_graph.GetMyMutableContextFromRoot(root_context)
    source = plant.get_source_id()
    for gid in plant.GetCollisionGeometriesForBody(plant.world_body()):
        scene_graph.AssignRole(context, source, gid, table_properties(changed), RoleAssign.kReplace)
    for gid in plant.GetCollisionGeometriesForBody(plant.GetBodyByName(TOOL_BODY)):
        scene_graph.AssignRole(context, source, gid, tip_properties(changed), RoleAssign.kReplace)


def scheduled_changes(scenario, station) -> list:
    """[(time, apply(root_context))] of the scenario's faults that change the world mid-run."""
    f = scenario.faults
    out = []
    if f.payload_mass > 0:
        out.append((float(f.payload_time), lambda root: add_payload(station.plant, root, f.payload_mass)))
    if f.mu_change > 0:
        out.append((float(f.mu_change_time), lambda root: change_mu(station, root, scenario, f.mu_change)))
    return sorted(out, key=lambda change: change[0])
