"""Meshcat in the station: the arm's illustration geometry and its contact forces drawn into a
browser page as the diagram runs (Drake's MeshcatVisualizer and ContactVisualizer).

Frames fall on plant steps only (`frame_period`), so a run drawn live is the run not drawn, to the
bit. views/viewing.py replays a saved run and keeps the page open.
"""

from __future__ import annotations

FORCE_SCALE = 0.005
"""The contact-force arrows' length per newton [m/N] (5 mm per newton), here and in the report."""


def start_meshcat(port: int | None = None):
    """A Meshcat server (Drake's StartMeshcat, which prints its URL; port None: the first free
    port from 7000)."""
    from pydrake.geometry import Meshcat, StartMeshcat

    return StartMeshcat() if port is None else Meshcat(port)


FRAME_PERIOD = 0.02
"""How often the page is drawn, in simulated time [s] (50 frames per simulated second)."""


def frame_period(time_step: float) -> float:
    """FRAME_PERIOD rounded to a whole number of plant steps: the simulator then stops for a
    frame only where it stops anyway, so a run drawn live is the run not drawn, to the bit."""
    return max(1, round(FRAME_PERIOD / time_step)) * time_step if time_step > 0 else FRAME_PERIOD


def add_meshcat_visualizers(builder, world, meshcat, time_step: float = 0.0):
    """Adds to builder the visualizer of world's illustration geometry and of its contact
    forces, drawing into meshcat every `frame_period(time_step)`; returns the
    MeshcatVisualizer (for its recording)."""
    from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, Role
    from pydrake.multibody.meshcat import ContactVisualizer, ContactVisualizerParams

    params = MeshcatVisualizerParams()
    params.role = Role.kIllustration
    params.publish_period = frame_period(time_step)
    visualizer = MeshcatVisualizer.AddToBuilder(builder, world.scene_graph, meshcat, params)
    contact = ContactVisualizerParams()
    contact.publish_period = params.publish_period
    contact.newtons_per_meter = 1.0 / FORCE_SCALE
    ContactVisualizer.AddToBuilder(builder, world.plant, meshcat, contact)
    return visualizer
