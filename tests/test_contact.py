"""The tip-table contact (SPEC section 2), on the contact rig: the URDF's pad mesh with the
scenario's properties, on the scenario's compliant table, in the scenario's plant config.

Pins: pressed at a constant normal force and sliding, the tangential/normal ratio is within 5%
of mu (measured 0.2000), the normal force within 1% of the commanded one, and it never drops to
zero while pressed (no chatter); mu from the scenario reaches the contact; and the alternative
that SPEC warns about (SAP with a relaxation time) chatters on the same rig, so the check bites.
"""

import pytest

from scorbot_drake.station.contact_rig import slide


@pytest.mark.parametrize("speed", [0.03, 0.1])
def test_pad_slides_with_coulomb_ratio_and_steady_force(paper, speed):
    r = slide(paper, normal_force=10.0, speed=speed, duration=1.0, window=0.4)
    assert r.speed == pytest.approx(speed, rel=0.1)  # it really slides
    assert r.ratio == pytest.approx(paper.table.mu, rel=0.05)
    assert r.normal_force_mean == pytest.approx(10.0, rel=0.01)
    assert r.normal_force_min > 0.99 * 10.0
    assert r.contact_lost_steps == 0


def test_mu_from_the_scenario_reaches_the_contact(paper):
    paper.table.mu = 0.35
    r = slide(paper, normal_force=10.0, speed=0.05, duration=1.0, window=0.4)
    assert r.ratio == pytest.approx(0.35, rel=0.05)


def test_sap_with_relaxation_time_chatters(paper):
    paper.plant.discrete_contact_approximation = "sap"
    paper.table.relaxation_time = 0.1
    paper.tip.relaxation_time = 0.1
    r = slide(paper, normal_force=10.0, speed=0.1, duration=1.0, window=0.4)
    assert r.contact_lost_steps > 0 or r.normal_force_std > 0.1 * 10.0
