"""The plant-only diagram: named systems, no display, and the arm held by a constant torque
pressing on the table with the force statics says (SPEC section 2)."""

import pytest

from scorbot_drake.station.builder import build_diagram
from scorbot_drake.station.statics import press


def test_diagram_has_named_systems_and_ports(paper):
    station = build_diagram(paper)
    d = station.diagram
    for name in ("plant", "scene_graph", "joint_friction", "ft_sensor"):
        assert d.HasSubsystemNamed(name)
    assert not any("meshcat" in d.GetSystems()[i].get_name().lower() for i in range(len(d.GetSystems())))
    assert d.GetInputPort("actuation").size() == 5
    for port in ("plant_state", "lambda", "F_E", "contact_results"):
        assert d.HasOutputPort(port)
    # The sensor's outputs do not depend on the actuation at the same instant: no algebraic loop
    # when a controller closes the loop from lambda to actuation.
    i = d.GetInputPort("actuation").get_index()
    assert not d.HasDirectFeedthrough(i, d.GetOutputPort("lambda").get_index())


@pytest.mark.parametrize("force", [5.0, 10.0, 20.0])
def test_constant_torque_presses_with_the_statics_force(paper, force):
    r = press(paper, normal_force=force, duration=1.0)
    assert r.lambda_measured == pytest.approx(force, rel=0.01)
    assert r.contact_force_z == pytest.approx(force, rel=0.01)
    assert r.lambda_min_after_settle > 0.99 * force
    # The pad sinks into the compliant table, deeper under a larger force.
    assert -2e-4 < r.tip_z < 0


def test_without_a_push_the_arm_rests_lightly(paper):
    r = press(paper, normal_force=0.0, duration=1.0)
    assert abs(r.lambda_measured) < 0.05
