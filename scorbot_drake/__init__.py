"""scorbot_drake: hybrid position/force control of the SCORBOT-ER 4pc with neural compensation,
as a Drake systems diagram (P. Gierlak, ICAISC 2012)."""

from .scenario import Scenario, ScenarioError, load_scenario

__all__ = ["Scenario", "ScenarioError", "load_scenario"]
__version__ = "0.1.0"
