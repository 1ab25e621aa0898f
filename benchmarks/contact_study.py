"""Measures the tip-table contact alternatives on the contact rig (SPEC section 2).

    python benchmarks/contact_study.py

Prints, for each tip and contact approximation, the tangential/normal ratio T/N (mu = 0.2),
the normal force (10 N commanded), its minimum, and the plant cost per step, at 0.03 and
0.1 m/s. The project's choice (rigid undercut pad, lagged, Hunt-Crossley 10 s/m) is the first row.
"""

import copy

from scorbot_drake.scenario.schema import Scenario
from scorbot_drake.station.contact_rig import TipSpec, slide


def variant(approx="lagged", relaxation=0.0, table_E=1e7):
    s = Scenario()
    s.plant.discrete_contact_approximation = approx
    s.table.relaxation_time = relaxation
    s.tip.relaxation_time = relaxation
    s.table.hydroelastic_modulus = table_E
    return s


CASES = [
    ("pad, lagged (chosen)", variant(), TipSpec()),
    ("pad, lagged, E = 1e6", variant(table_E=1e6), TipSpec()),
    ("pad, sap, tau = 0", variant("sap", 0.0), TipSpec()),
    ("pad, sap, tau = 0.1 s", variant("sap", 0.1), TipSpec()),
    ("rigid sphere r 5 mm, lagged", variant(), TipSpec("sphere", 0.005, resolution_hint=0.001)),
    ("rigid sphere r 10 mm, lagged", variant(), TipSpec("sphere", 0.010, resolution_hint=0.002)),
    ("compliant sphere r 10 mm, lagged", variant(), TipSpec("sphere", 0.010, compliant=True, resolution_hint=0.002)),
]


def main():
    print(f"{'case':36s} {'v m/s':>6s} {'T/N':>7s} {'N mean':>8s} {'N min':>8s} {'N std':>8s} {'us/step':>8s}")
    for name, scenario, tip in CASES:
        for v in (0.03, 0.1):
            try:
                r = slide(copy.deepcopy(scenario), tip, speed=v)
                print(f"{name:36s} {v:6.2f} {r.ratio:7.4f} {r.normal_force_mean:8.3f} {r.normal_force_min:8.3f} "
                      f"{r.normal_force_std:8.4f} {r.us_per_step:8.0f}")
            except Exception as e:  # a solver failure is a result too
                print(f"{name:36s} {v:6.2f} failed: {str(e).splitlines()[0][:60]}")


if __name__ == "__main__":
    main()
