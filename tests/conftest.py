import pytest

from scorbot_drake.scenario import Scenario, load_scenario


@pytest.fixture
def paper() -> Scenario:
    return load_scenario("paper")
