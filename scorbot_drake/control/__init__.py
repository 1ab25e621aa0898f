"""The controllers: the hybrid position/force law (P-17) around a compensator f_hat, and the
registry of the named ones.

What a controller of one's own is written against (docs/extending.md), from here:

    from scorbot_drake.control import Compensator, ControlSignals, HybridForceController, effort_limits

`Compensator` (f_hat and its state's derivative; `NoCompensator`, f_hat = 0), `ControlSignals`
(what the law hands it at each sample), `HybridForceController` (the law around it, a Drake
LeafSystem) and `effort_limits(plant)` (the actuators' limits the law clamps u at). A compensator
is named for the command line with `scorbot_drake.register_controller`.
"""

from .compensator import Compensator, ControlSignals, NoCompensator
from .hybrid import HybridForceController
from .registry import effort_limits

__all__ = ["Compensator", "ControlSignals", "NoCompensator", "HybridForceController", "effort_limits"]
