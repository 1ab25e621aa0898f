"""scorbot_drake: hybrid position/force control of the SCORBOT-ER 4pc with neural compensation,
as a Drake systems diagram (P. Gierlak, ICAISC 2012)."""

from .common.checks import ScenarioError
from .control.registry import register_controller  # noqa: E402
from .runs.compare import compare  # noqa: E402
from .runs.simulate import simulate  # noqa: E402
from .scenario.schema import (
           Scenario,
           load_scenario,
           register_force_profile,
           register_path,
           register_surface,
)
from .station.builder import build_diagram  # noqa: E402  (after scenario: it is upstream)

__all__ = ["Scenario", "ScenarioError", "load_scenario", "build_diagram", "simulate", "compare",
           "register_surface", "register_path", "register_force_profile", "register_controller"]
__version__ = "0.1.0"
