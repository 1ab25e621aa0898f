import pytest

from scorbot_drake.scenario.schema import Scenario, load_scenario


@pytest.fixture
def paper() -> Scenario:
    return load_scenario("paper")


def distinct_gains(s: Scenario) -> Scenario:
    """Gains that differ per joint and from the paper's, saturation off: a unit test of a law
    with them cannot pass by a swapped index or a gain of 1."""
    s.controller.Lambda = [1.5, 2.0, 2.5, 3.0]
    s.controller.K_D = [1.1, 1.2, 1.3, 1.4, 1.5]
    s.controller.K_F = 2.5
    s.controller.saturate = False
    return s


def fix_controller_inputs(ctrl, ctx, values: dict) -> None:
    """Fixes a controller's three input ports from the signals by name: plant_state, lambda,
    F_E, theta1d, theta1d_dot, theta1d_ddot, lambda_d (packed by the sensor's and the
    reference's layouts; the entries the law does not read get distinct numbers)."""
    import numpy as np

    from scorbot_drake.common.ports import READING, REFERENCE

    reading = READING.pack(**{"lambda": values["lambda"], "F_E": values["F_E"], "wrench_D_W": np.arange(6.0)})
    reference = REFERENCE.pack(theta1d=values["theta1d"], theta1d_dot=values["theta1d_dot"],
                               theta1d_ddot=values["theta1d_ddot"], lambda_d=values["lambda_d"],
                               q_d=np.full(5, 0.1), qdot_d=np.full(5, 0.2), qddot_d=np.full(5, 0.3))
    ctrl.GetInputPort("plant_state").FixValue(ctx, np.asarray(values["plant_state"], float))
    ctrl.GetInputPort("sensor_reading").FixValue(ctx, reading)
    ctrl.GetInputPort("reference").FixValue(ctx, reference)
