"""The tips on the curved surfaces, on the rig of benchmarks/contact_surfaces.py (a slider that
presses the tip at 10 N along the surface normal and slides it along a path on the surface, the
pad held normal by a pitch joint), with the project's contact settings.

Pins: the flat pad held normal keeps T/N within 1% of mu = 0.2 on the sphere and round the
cylinder's arc; the compliant 20 mm ball of E = 1e6 Pa (the setup README recommends for a tip at
a fixed pitch) keeps it within 5% on the sphere where the normal tilts 25 deg from the tool; and a
rigid 10 mm ball over-reports by more than 10% at 0.1 m/s there (plowing), so the check bites.
Never a lost contact.
"""

import importlib.util
import sys
from pathlib import Path

import pytest

_SPEC = importlib.util.spec_from_file_location(
    "contact_surfaces", Path(__file__).resolve().parent.parent / "benchmarks" / "contact_surfaces.py"
)
rig = importlib.util.module_from_spec(_SPEC)
sys.modules["contact_surfaces"] = rig  # its dataclasses look their module up
_SPEC.loader.exec_module(rig)
CASES = {c.name: c for c in rig.all_cases()}


@pytest.mark.parametrize("name, tolerance", [("pad sphere great h5", 0.01), ("pad cyl arc h5", 0.01),
                                             ("ball compliant E1e+06 r20 h4 sphere", 0.05)])
def test_tip_slides_on_the_curved_surface_with_the_coulomb_ratio(name, tolerance):
    r = rig.run_case(CASES[name])
    assert "error" not in r, r.get("error")
    for v in rig.SPEEDS:
        res = r[f"v{v:g}"]
        assert res["tn"] == pytest.approx(rig.MU, rel=tolerance), (v, res["tn"])
        assert res["lost_steps"] == 0
        assert res["N_min"] > 9.5


def test_a_rigid_ball_over_reports_friction_on_the_sphere():
    r = rig.run_case(CASES["ball rigid r10 h2 sphere"])
    assert r["v0.1"]["tn"] > 1.10 * rig.MU
