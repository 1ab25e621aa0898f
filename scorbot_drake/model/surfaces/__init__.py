"""Contact surfaces, a module per kind (plane.py, sphere.py, cylinder.py) on base.py's `Surface`.

A scenario names its surface by a config class's YAML tag: `Table` (the default), `Plane`,
`Sphere`, `Cylinder` (`surface: !Sphere {center: [0.35, 0, 0.08], radius: 0.08}`). Each config
checks its own keys and builds its surface; `SURFACES` lists them. A new kind is one file: a
`Surface` subclass (phi, its gradient and Hessian, the (u, v) chart, a shape) and its config class
(`check(key)`, `build(scenario)`), registered with `scorbot_drake.register_surface`.
"""

from .cylinder import Cylinder
from .plane import Plane, Table
from .sphere import Sphere

SURFACES = [Table, Plane, Sphere, Cylinder]
"""The surfaces a scenario may name, by their YAML tag (`surface: !Sphere {...}`); the first is
the default. A surface of one's own: a config class with check(key) and build(scenario) (a
subclass of Body to add a solid), registered with `register_surface` before the scenario loads."""
