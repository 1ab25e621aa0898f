"""scorbot_drake: hybrid position/force control of the SCORBOT-ER 4pc with neural compensation,
as a Drake systems diagram (P. Gierlak, ICAISC 2012)."""

from .scenario import (
    Scenario, ScenarioError, load_scenario, register_force_profile, register_path, register_surface,
)
from .registry import register_controller  # noqa: E402
from .diagram import build_diagram  # noqa: E402  (after scenario: it is upstream)
from .simulate import simulate  # noqa: E402
from .compare import compare  # noqa: E402


__all__ = ["Scenario", "ScenarioError", "load_scenario", "build_diagram", "simulate", "compare",
           "register_surface", "register_path", "register_force_profile", "register_controller"]
__version__ = "0.1.0"
