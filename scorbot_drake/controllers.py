"""The former home of the controllers by name: scorbot_drake/registry.py now (read from here too)."""

from .registry import (  # noqa: F401
    CONTROLLERS, check_controller_spec, controller_names, effort_limits, is_controller_spec, load_factory,
    make_controller, register_controller,
)

CONTROLLER_NAMES = tuple(CONTROLLERS)
"""The built-in controllers' names (registry.controller_names() includes those registered since)."""
