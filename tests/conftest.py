import pytest

from scorbot_drake.scenario import Scenario, load_scenario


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
