"""The station builder's switches (StationParts) and its check of a controller's ports.

Pinned: a piece left out takes its system and its signals with it and leaves the port it fed
open, as a diagram input of that name and size; the open ports are the very ports the full
station wires (fed the full station's values, the controller computes the same torque to the
last bit); the log can record named signals only; a controller without a port the station
wires is refused with a ValueError naming what is missing and what the station offers.
"""

import numpy as np
import pytest
from numpy.testing import assert_array_equal
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from scorbot_drake import load_scenario
from scorbot_drake.common.ports import READING, REFERENCE
from scorbot_drake.station.builder import add_station, build_diagram
from scorbot_drake.station.parts import CONTROLLER_INPUTS, StationParts


def systems(station):
    d = station.diagram
    return {d.GetSystems()[i].get_name() for i in range(len(d.GetSystems()))}


def inputs(station):
    d = station.diagram
    return {d.get_input_port(i).get_name(): d.get_input_port(i).size() for i in range(d.num_input_ports())}


def test_the_full_station_leaves_no_port_open(paper):
    station = build_diagram(paper, "pd")
    assert inputs(station) == {}
    assert {"plant", "joint_friction", "ft_sensor", "controller", "reference", "controller_actuation"} <= systems(station)
    assert build_diagram(paper).diagram.num_input_ports() == 1  # the plant alone: its actuation


@pytest.mark.parametrize("parts, gone, open_ports, lost_signals", [
    (StationParts(friction=False), {"joint_friction"}, {"applied_generalized_force": 5}, {"joint_friction"}),
    (StationParts(sensor=False), {"ft_sensor"}, {"sensor_reading": READING.size}, {"lambda", "ft_sensor.reading"}),
    (StationParts(reference=False), {"reference"}, {"reference": REFERENCE.size}, {"reference.samples"}),
    (StationParts(diagnostics=False), {"controller_actuation"}, {}, set()),
    (StationParts(unwired=("plant_state",)), set(), {"plant_state": 10}, set()),
])
def test_a_piece_left_out_leaves_its_port_open(paper, parts, gone, open_ports, lost_signals):
    station = build_diagram(paper, "pd", parts=parts)
    assert not gone & systems(station)
    assert inputs(station) == open_ports
    for name in lost_signals:
        assert not station.diagram.HasOutputPort(name)
    assert station.diagram.HasOutputPort("plant_state")


def test_open_ports_are_the_ports_the_full_station_wires(paper):
    full = build_diagram(paper, "neural")
    context = full.diagram.CreateDefaultContext()
    fed = {"plant_state": full.diagram.GetOutputPort("plant_state").Eval(context),
           "sensor_reading": full.diagram.GetOutputPort("ft_sensor.reading").Eval(context),
           "reference": full.diagram.GetOutputPort("reference.samples").Eval(context)}
    u = full.diagram.GetOutputPort("controller.actuation").Eval(context)
    bare = build_diagram(paper, "neural", parts=StationParts(sensor=False, reference=False, unwired=("plant_state",)))
    assert set(inputs(bare)) == set(CONTROLLER_INPUTS)
    bare_context = bare.diagram.CreateDefaultContext()
    for name, value in fed.items():
        bare.diagram.GetInputPort(name).FixValue(bare_context, value)
    assert np.ptp(u) > 0  # a torque that says something
    assert_array_equal(bare.diagram.GetOutputPort("controller.actuation").Eval(bare_context), u)


def test_without_diagnostics_the_log_records_the_actuation_port(paper):
    station = build_diagram(paper, "neural", log=True, parts=StationParts(diagnostics=False))
    names = [name for name, _ in station.packed["log"]]
    assert "controller.actuation" in names and "controller.compensator_state" in names
    assert "controller.e" not in names and "controller.L_s" not in names
    full = [name for name, _ in build_diagram(paper, "neural", log=True).packed["log"]]
    assert "controller.e" in full


def test_the_log_can_record_named_signals_only(paper):
    station = build_diagram(paper, log=("plant_state", "ft_sensor.reading"))
    assert station.packed["log"] == [("plant_state", 10), *READING]
    alone = build_diagram(paper, log=("plant_state",))
    assert alone.packed["log"] == [("plant_state", 10)] and "log_signals" not in systems(alone)
    with pytest.raises(ValueError, match=r"no such signal.*plant_state"):
        build_diagram(paper, log=("plant_stat",))


def test_add_station_leaves_the_open_ports_to_the_caller(paper):
    builder = DiagramBuilder()
    station = add_station(builder, paper, parts=StationParts(friction=False, sensor=False))
    assert station.diagram is None and station.ft_sensor is None and station.joint_friction is None
    assert set(station.inputs) == {"applied_generalized_force", "actuation"}
    assert "plant_state" in station.outputs and "lambda" not in station.outputs


def test_hardware_mode_holds_what_replaces_the_sensor():
    s = load_scenario("hardware")
    station = build_diagram(s, "pd", parts=StationParts(sensor=False))
    assert {"encoders", "hold_reading", "hold_actuation"} <= systems(station)  # a reading fed from outside
    assert {"encoders", "hold_wrench", "wrench_split", "hold_actuation"} <= systems(build_diagram(s, "pd"))
    assert inputs(station) == {"sensor_reading": READING.size}
    unwired = build_diagram(s, "pd", parts=StationParts(unwired=("plant_state",)))
    assert "encoders" not in systems(unwired) and inputs(unwired) == {"plant_state": 10}


def test_unwired_names_a_controller_input():
    with pytest.raises(ValueError, match=r"unwired.*plant_state, sensor_reading, reference"):
        StationParts(unwired=("lambda",))


class OldController(LeafSystem):
    """A controller with the one-signal input ports of before (no longer wired)."""

    def __init__(self, actuation: bool = True):
        super().__init__()
        self.DeclareVectorInputPort("plant_state", 10)
        for name, size in (("lambda", 1), ("F_E", 6), ("theta1d", 4), ("lambda_d", 1)):
            self.DeclareVectorInputPort(name, size)
        if actuation:
            self.DeclareVectorOutputPort("actuation", 5, lambda context, out: out.SetFromVector(np.zeros(5)))


def test_a_controller_missing_ports_is_refused_by_name(paper):
    with pytest.raises(ValueError) as e:
        build_diagram(paper, OldController())
    msg = str(e.value)
    assert "input 'sensor_reading'" in msg and "input 'reference'" in msg and "input 'plant_state'" not in msg
    assert "the station offers the inputs plant_state (10), sensor_reading (13), reference (28)" in msg
    assert "the output actuation (5)" in msg and "lambda, F_E, theta1d, lambda_d" in msg
    with pytest.raises(ValueError, match=r"output 'actuation'"):
        build_diagram(paper, OldController(actuation=False))


def test_a_phased_task_builds_its_controller_phased_and_refuses_one_that_is_not(paper):
    """The hybrid law reads its `mode` input only when built with phased=True: a named
    controller is built so where the station wires the phases (a task with an approach, its
    sensor and reference in), and a controller given as a system must say it is."""
    from scorbot_drake.control import (
        HybridForceController,
        NoCompensator,
        effort_limits,
    )
    from scorbot_drake.model.kinematics import ConstraintKinematics

    touchdown = load_scenario("touchdown")
    assert build_diagram(touchdown, "pd").controller.phased
    assert not build_diagram(paper, "pd").controller.phased
    assert not build_diagram(touchdown, "pd", parts=StationParts(sensor=False)).controller.phased
    kin = ConstraintKinematics.from_scenario(touchdown)

    def own(phased):
        return HybridForceController(kin, touchdown.controller, NoCompensator(), effort_limits(kin.plant), phased=phased)

    assert build_diagram(touchdown, own(True)).controller.phased
    with pytest.raises(ValueError, match=r"phased=True"):
        build_diagram(touchdown, own(False))
    with pytest.raises(ValueError, match=r"no phases to wire"):
        build_diagram(paper, HybridForceController(kin, paper.controller, NoCompensator(), effort_limits(kin.plant),
                                                   phased=True))
