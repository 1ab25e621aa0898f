"""Task paths and force profiles (scorbot_drake.task: curves, polyline, force_profiles).

Pinned: every curve's c' and c'' equal central finite differences of c and c' (h = 1e-5, to 1e-6
of their scale; the differences' own error is ~1e-9 of it), also at psi = 0 and round every blend's
ends; c, c', c'' repeat after 2 pi; the starting points and directions. PolylineCurve: c, c', c''
continuous across each blend end (a line + circular arc would jump c'' by (L / 2 pi)^2 / r); the
blends start and end at the fillet's tangent points P -+ r tan(turn/2) e; |c'| = L / (2 pi), and the
Richardson-extrapolated chord speed equals it to 1e-8 (so s really is arc length); the chord length
of the whole curve equals `length` to 1e-9; a unit square's length tends to 4 as r -> 0 and lies
between 4 - 8r + 4 sqrt(2) r and 4; convex polygons keep the curve inside; curvature is 0 on the
straight pieces and has the turn's sign on the blends; max_curvature is the sampled maximum and
1.13-1.18 / r; the refusals. Closed-form lengths of CircleCurve and OscillationCurve, FigureEightCurve's against a
chord sum. Force profiles: values at known times, rates against finite differences, C1 at the ramp
ends, the refusals.
"""

import math

import numpy as np
import pytest

from scorbot_drake.task.curves import CircleCurve, FigureEightCurve, OscillationCurve
from scorbot_drake.task.force_profiles import (
    ForceProfile,
    RampHoldProfile,
    SinusoidProfile,
    StepsProfile,
)
from scorbot_drake.task.polyline import PolylineCurve

TWO_PI = 2.0 * math.pi
H = 1e-5  # finite-difference step in psi

SQUARE = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
PENTAGON = [(0.30, 0.00), (0.42, 0.05), (0.45, 0.16), (0.36, 0.22), (0.27, 0.12)]  # convex, ccw
TRIANGLE_CW = [(0.0, 0.0), (0.05, 0.12), (0.15, -0.02)]  # convex, clockwise
L_SHAPE = [(0.0, 0.0), (0.2, 0.0), (0.2, 0.1), (0.1, 0.1), (0.1, 0.2), (0.0, 0.2)]  # one concave corner
SQUARE_WITH_MIDPOINT = [(0.0, 0.0), (0.1, 0.0), (0.2, 0.0), (0.2, 0.2), (0.0, 0.2)]  # no turn at waypoint 1


def curves():
    return {
        "circle": CircleCurve((0.1, -0.2), 0.05, start_angle=0.7),
        "figure_eight": FigureEightCurve((0.3, 0.1), (0.08, 0.04)),
        "oscillation": OscillationCurve((0.2, 0.0), (3.0, 4.0), 0.02),
        "square": PolylineCurve(SQUARE, 0.1),
        "pentagon": PolylineCurve(PENTAGON, 0.02),
        "triangle_cw": PolylineCurve(TRIANGLE_CW, 0.01),
        "l_shape": PolylineCurve(L_SHAPE, 0.03),
        "square_with_midpoint": PolylineCurve(SQUARE_WITH_MIDPOINT, 0.04),
    }


CURVES = curves()
POLYLINES = {k: v for k, v in CURVES.items() if isinstance(v, PolylineCurve)}


def cross(a, b):
    return a[0] * b[1] - a[1] * b[0]


def curvature(curve, psi):
    _, d1, d2 = curve.at(psi)
    return cross(d1, d2) / np.linalg.norm(d1) ** 3


def junctions(curve):
    return [p for _, a, b in getattr(curve, "blend_phases", ()) for p in (a, b)]


def sample_phases(curve):
    """~50 phases incl. 0 away from the junctions, plus points 2h and 1e-3 either side of each."""
    ps = [p for p in np.linspace(0.0, TWO_PI, 50, endpoint=False)
          if all(abs(p - j) > 3 * H for j in junctions(curve))]
    for j in junctions(curve):
        ps += [j - 2 * H, j + 2 * H, j - 1e-3, j + 1e-3]
    return ps


# --- derivatives and periodicity ----------------------------------------------------------------


@pytest.mark.parametrize("name", list(CURVES))
def test_derivatives_match_finite_differences(name):
    curve = CURVES[name]
    phases = sample_phases(curve)
    assert 0.0 in phases
    rows = []
    for p in phases:
        cm, dm, _ = curve.at(p - H)
        cp, dp, _ = curve.at(p + H)
        _, d1, d2 = curve.at(p)
        rows.append((d1, (cp - cm) / (2 * H), d2, (dp - dm) / (2 * H)))
    d1, fd1, d2, fd2 = (np.array(x) for x in zip(*rows))
    scale1 = np.max(np.linalg.norm(d1, axis=1))
    scale2 = np.max(np.linalg.norm(d2, axis=1))
    assert scale1 > 0 and scale2 > 0
    assert np.max(np.linalg.norm(fd1 - d1, axis=1)) <= 1e-6 * scale1
    assert np.max(np.linalg.norm(fd2 - d2, axis=1)) <= 1e-6 * scale2


@pytest.mark.parametrize("name", list(CURVES))
def test_at_many_equals_at(name):
    """The arrays the reference is sampled with: every curve's `at_many` is its `at` at each phase
    (the polyline's blends and straight pieces, the junctions, negative phases and later laps)."""
    curve = CURVES[name]
    psi = np.array(sample_phases(curve) + [-7.3, -1e-9, TWO_PI - 1e-9, 10.0, 40.0] + junctions(curve))
    many = curve.at_many(psi)
    for i, rows in enumerate(zip(*(curve.at(float(x)) for x in psi))):
        assert many[i].shape == (len(psi), 2)
        np.testing.assert_allclose(many[i], np.array(rows), rtol=0, atol=1e-15)


@pytest.mark.parametrize("name", list(CURVES))
def test_periodic(name):
    curve = CURVES[name]
    for p in [-7.3, -1e-9, 0.0, 0.5, 3.0, TWO_PI - 1e-9, 10.0, *junctions(curve)]:
        a = curve.at(p)
        for k in (1, 2, -1):
            b = curve.at(p + k * TWO_PI)
            for x, y in zip(a, b):
                assert x.shape == (2,)
                np.testing.assert_allclose(x, y, rtol=0, atol=1e-12)


def test_starting_points_and_directions():
    c, d1, d2 = CircleCurve((0.1, -0.2), 0.05, start_angle=0.7).at(0.0)
    np.testing.assert_allclose(c, [0.1 + 0.05 * math.cos(0.7), -0.2 + 0.05 * math.sin(0.7)], atol=1e-15)
    np.testing.assert_allclose(d1, [-0.05 * math.sin(0.7), 0.05 * math.cos(0.7)], atol=1e-15)  # ccw
    np.testing.assert_allclose(CircleCurve((0, 0), 1.0).at(math.pi / 2)[0], [0, 1], atol=1e-15)

    eight = FigureEightCurve((0.3, 0.1), (0.08, 0.04))
    c0, d0, _ = eight.at(0.0)
    cpi, dpi, _ = eight.at(math.pi)
    np.testing.assert_allclose(c0, [0.3, 0.1], atol=1e-15)
    np.testing.assert_allclose(cpi, [0.3, 0.1], atol=1e-15)  # crosses itself at the centre
    np.testing.assert_allclose(d0, [0.08, 0.08], atol=1e-15)
    assert abs(cross(d0, dpi)) > 1e-3  # two different directions at the crossing
    np.testing.assert_allclose(eight.at(math.pi / 4)[0], [0.3 + 0.08 * math.sqrt(0.5), 0.14], atol=1e-15)

    osc = OscillationCurve((0.2, 0.0), (3.0, 4.0), 0.02)
    np.testing.assert_allclose(osc.at(0.0)[0], [0.2, 0.0], atol=1e-15)
    np.testing.assert_allclose(osc.at(math.pi / 2)[0], [0.2 + 0.012, 0.016], atol=1e-15)
    np.testing.assert_allclose(osc.at(math.pi / 2)[1], [0, 0], atol=1e-15)  # turns round at rest

    sq = POLYLINES["square"]
    c, d1, d2 = sq.at(0.0)
    np.testing.assert_allclose(c, [0.5, 0.0], atol=1e-15)  # middle of segment 0, heading to P1
    np.testing.assert_allclose(d1, [sq.length / TWO_PI, 0.0], atol=1e-15)
    np.testing.assert_allclose(d2, [0, 0], atol=1e-15)
    # unequal blends on segment 0: the middle of its straight piece
    pent = POLYLINES["pentagon"]
    P = np.array(PENTAGON)
    e0 = (P[1] - P[0]) / np.linalg.norm(P[1] - P[0])
    d = pent.tangent_distances
    assert abs(d[0] - d[1]) > 1e-3
    np.testing.assert_allclose(pent.at(0.0)[0], 0.5 * (P[0] + d[0] * e0 + P[1] - d[1] * e0), atol=1e-15)


# --- polyline ------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", list(POLYLINES))
def test_polyline_continuous_across_blend_ends(name):
    curve = POLYLINES[name]
    v = curve.length / TWO_PI
    delta = 1e-9
    assert junctions(curve)
    for j in junctions(curve):
        (c_m, d_m, dd_m), (c_p, d_p, dd_p) = curve.at(j - delta), curve.at(j + delta)
        assert np.linalg.norm(c_p - c_m) <= 2.5 * delta * v
        assert np.linalg.norm(d_p - d_m) <= 1e-6 * v
        # a circular arc would jump by v^2 / r here
        assert np.linalg.norm(dd_p - dd_m) <= 1e-6 * v**2 * curve.max_curvature


@pytest.mark.parametrize("name", list(POLYLINES))
def test_polyline_blends_at_fillet_tangent_points(name):
    curve = POLYLINES[name]
    P = np.asarray(curve.waypoints)
    n = len(P)
    turning = [i for i in range(n) if abs(curve.turns[i]) > 1e-9]
    assert sorted(i for i, _, _ in curve.blend_phases) == turning
    for i, a, b in curve.blend_phases:
        e_in = (P[i] - P[i - 1]) / np.linalg.norm(P[i] - P[i - 1])
        e_out = (P[(i + 1) % n] - P[i]) / np.linalg.norm(P[(i + 1) % n] - P[i])
        turn = math.atan2(cross(e_in, e_out), e_in @ e_out)
        d = curve.blend_radius * math.tan(abs(turn) / 2)
        np.testing.assert_allclose(curve.at(a)[0], P[i] - d * e_in, atol=1e-14)
        np.testing.assert_allclose(curve.at(b)[0], P[i] + d * e_out, atol=1e-14)
        np.testing.assert_allclose(curve.at(a)[1] / np.linalg.norm(curve.at(a)[1]), e_in, atol=1e-14)
        np.testing.assert_allclose(curve.at(b)[1] / np.linalg.norm(curve.at(b)[1]), e_out, atol=1e-14)


@pytest.mark.parametrize("name", list(POLYLINES))
def test_polyline_constant_speed_is_arc_length(name):
    curve = POLYLINES[name]
    v = curve.length / TWO_PI
    phases = list(np.linspace(0.0, TWO_PI, 40, endpoint=False))
    for _, a, b in curve.blend_phases:
        phases += list(a + (b - a) * np.array([0.05, 0.25, 0.5, 0.7, 0.95]))
    h = 1e-3
    worst = 0.0
    for p in phases:
        assert abs(np.linalg.norm(curve.at(p)[1]) - v) <= 1e-12 * v

        def chord(h):
            return np.linalg.norm(curve.at(p + h)[0] - curve.at(p - h)[0]) / (2 * h)

        speed = (4.0 * chord(h / 2) - chord(h)) / 3.0  # Richardson: chord = v (1 - (k v h)^2 / 6 + ...)
        worst = max(worst, abs(speed - v) / v)
    assert worst <= 1e-8


def test_polyline_chord_length_equals_length():
    curve = POLYLINES["square"]

    def chord_sum(n):
        pts = np.array([curve.at(p)[0] for p in np.linspace(0.0, TWO_PI, n + 1)])
        return np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))

    l1, l2 = chord_sum(1500), chord_sum(3000)
    assert abs((4 * l2 - l1) / 3 - curve.length) <= 1e-9 * curve.length
    assert abs(l2 - curve.length) > 1e-9 * curve.length  # the extrapolation is doing the work


def test_unit_square_length():
    assert abs(PolylineCurve(SQUARE, 1e-7).length - 4.0) < 1e-6
    for r in (0.05, 0.1, 0.3, 0.5):
        length = PolylineCurve(SQUARE, r).length
        # each blend is a convex curve in the triangle A P B: longer than |AB|, shorter than 2r
        assert 4.0 - 8 * r + 4 * math.sqrt(2) * r < length < 4.0
        # and a little longer than with circular fillets, 4 - 8r + 2 pi r
        assert 0.0 < length - (4.0 - 8 * r + TWO_PI * r) < 0.25 * r


@pytest.mark.parametrize("name,points", [("square", SQUARE), ("pentagon", PENTAGON), ("triangle_cw", TRIANGLE_CW)])
def test_polyline_inside_convex_hull(name, points):
    curve = POLYLINES[name]
    P = np.array(points)
    orient = np.sign(sum(cross(P[i], P[(i + 1) % len(P)]) for i in range(len(P))))
    pts = np.array([curve.at(p)[0] for p in np.linspace(0.0, TWO_PI, 800, endpoint=False)])
    for i in range(len(P)):
        e = P[(i + 1) % len(P)] - P[i]
        side = orient * (e[0] * (pts[:, 1] - P[i, 1]) - e[1] * (pts[:, 0] - P[i, 0]))
        assert side.min() >= -1e-12


@pytest.mark.parametrize("name", list(POLYLINES))
def test_polyline_curvature_zero_on_straight_pieces(name):
    curve = POLYLINES[name]
    bounds = sorted(junctions(curve))
    edges = [0.0, *bounds, TWO_PI]
    straight = [(a, b) for a, b in zip(edges[:-1], edges[1:])
                if not any(abs(a - s) < 1e-12 and abs(b - e) < 1e-12 for _, s, e in curve.blend_phases)]
    assert straight
    for a, b in straight:
        for p in a + (b - a) * np.array([1e-6, 0.3, 0.5, 0.9, 1 - 1e-6]):
            assert np.all(curve.at(p)[2] == 0.0)
    for i, a, b in curve.blend_phases:
        k = curvature(curve, 0.5 * (a + b))
        assert k * np.sign(curve.turns[i]) > 0.5 / curve.blend_radius  # bends the way the corner turns


@pytest.mark.parametrize("name", list(POLYLINES))
def test_polyline_max_curvature(name):
    curve = POLYLINES[name]
    sampled = max(abs(curvature(curve, p)) for _, a, b in curve.blend_phases for p in np.linspace(a, b, 301))
    assert math.isfinite(curve.max_curvature)
    assert sampled <= curve.max_curvature * (1 + 1e-9)
    assert curve.max_curvature <= sampled * (1 + 1e-3)
    assert 1.12 / curve.blend_radius <= curve.max_curvature <= 1.19 / curve.blend_radius


def test_polyline_sharp_turn_peak_curvature():
    r = 0.002  # a corner turning by 170 deg: d = r tan(85 deg) = 11.4 r
    curve = PolylineCurve([(0.0, 0.0), (0.1, 0.0), (0.0, 0.1 * math.tan(math.radians(10.0)))], r)
    assert math.degrees(abs(curve.turns[1])) == pytest.approx(170.0)
    assert 1.12 / r <= curve.max_curvature <= 1.19 / r
    _, a, b = next(x for x in curve.blend_phases if x[0] == 1)
    assert abs(np.linalg.norm(curve.at(b)[0] - curve.at(a)[0]) - 2 * r * math.sin(math.radians(85.0))) < 1e-12


def test_polyline_refusals():
    with pytest.raises(ValueError, match="at least 3"):
        PolylineCurve([(0, 0), (1, 0)], 0.1)
    with pytest.raises(ValueError, match="waypoints 1 and 2 coincide"):
        PolylineCurve([(0, 0), (1, 0), (1, 0), (0, 1)], 0.1)
    with pytest.raises(ValueError, match="waypoints 3 and 0 coincide"):
        PolylineCurve([(0, 0), (1, 0), (0, 1), (0, 0)], 0.1)
    with pytest.raises(ValueError, match=r"corner 1 at \[1\.0, 0\.0\] turns by 179\.943 deg"):
        PolylineCurve([(0, 0), (1, 0), (0, 1e-3)], 1e-6)
    with pytest.raises(ValueError, match=r"corners 0 and 1 overlap on segment 0 .*length 1 m.*0\.6 \+ 0\.6"):
        PolylineCurve(SQUARE, 0.6)
    PolylineCurve(SQUARE, 0.5)  # the blends may touch
    with pytest.raises(ValueError, match="blend_radius"):
        PolylineCurve(SQUARE, 0.0)
    with pytest.raises(ValueError, match="blend_radius"):
        PolylineCurve(SQUARE, float("nan"))
    with pytest.raises(ValueError, match="waypoints"):
        PolylineCurve([(0, 0), (1, float("inf")), (0, 1)], 0.1)
    with pytest.raises(ValueError, match="waypoints"):
        PolylineCurve([(0, 0, 0), (1, 0, 0), (0, 1, 0)], 0.1)


# --- other curves --------------------------------------------------------------------------------


def chord_length(curve, n):
    pts = np.array([curve.at(p)[0] for p in np.linspace(0.0, TWO_PI, n + 1)])
    return float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))


def test_closed_form_lengths():
    assert CircleCurve((0, 0), 0.05).length == pytest.approx(TWO_PI * 0.05, rel=1e-15)
    assert OscillationCurve((0, 0), (1, 1), 0.03).length == pytest.approx(0.12, rel=1e-15)
    osc = CURVES["oscillation"]
    assert chord_length(osc, 400) == pytest.approx(osc.length, rel=1e-12)  # n/4 whole: hits the ends
    circ = CURVES["circle"]
    l1, l2 = chord_length(circ, 500), chord_length(circ, 1000)
    assert (4 * l2 - l1) / 3 == pytest.approx(circ.length, rel=1e-10)
    eight = CURVES["figure_eight"]
    l1, l2 = chord_length(eight, 2000), chord_length(eight, 4000)
    assert (4 * l2 - l1) / 3 == pytest.approx(eight.length, rel=1e-10)
    assert abs(l2 - eight.length) > 1e-10 * eight.length


def test_curve_refusals():
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="radius"):
            CircleCurve((0, 0), bad)
    with pytest.raises(ValueError, match="center"):
        CircleCurve((0, float("nan")), 1.0)
    with pytest.raises(ValueError, match="start_angle"):
        CircleCurve((0, 0), 1.0, start_angle=float("inf"))
    with pytest.raises(ValueError, match="amplitude"):
        FigureEightCurve((0, 0), (0.0, 0.1))
    with pytest.raises(ValueError, match="amplitude"):
        FigureEightCurve((0, 0), (0.1,))
    with pytest.raises(ValueError, match="direction"):
        OscillationCurve((0, 0), (0, 0), 0.1)
    with pytest.raises(ValueError, match="amplitude"):
        OscillationCurve((0, 0), (1, 0), -0.1)


# --- force profiles ------------------------------------------------------------------------------


def fd_rate(profile, t, h=1e-6):
    return (profile.at(t + h)[0] - profile.at(t - h)[0]) / (2 * h)


def check_rates(profile, times, tol):
    for t in times:
        assert profile.at(t)[1] == pytest.approx(fd_rate(profile, t), rel=tol, abs=tol)


def check_c1_at(profile, t, delta=1e-10):
    (l_m, r_m), (l_p, r_p) = profile.at(t - delta), profile.at(t + delta)
    assert abs(l_p - l_m) < 1e-6
    assert abs(r_p - r_m) < 1e-6


def test_ramp_hold():
    p = RampHoldProfile(12.0, 0.8)
    assert isinstance(p, ForceProfile)
    assert p.at(-1.0) == (0.0, 0.0)
    assert p.at(0.0) == (0.0, 0.0)
    assert p.at(0.4) == pytest.approx((6.0, 12.0 * 1.875 / 0.8), rel=1e-14)
    assert p.at(0.8) == pytest.approx((12.0, 0.0), abs=1e-13)
    assert p.at(30.0) == (12.0, 0.0)
    assert p.at(0.2)[0] == pytest.approx(12.0 * (10 / 64 - 15 / 256 + 6 / 1024), rel=1e-14)
    check_rates(p, [0.05, 0.2, 0.4, 0.61, 0.79, 1.5], 1e-7)
    for t in (0.0, 0.8):
        check_c1_at(p, t)


def test_steps():
    p = StepsProfile([2.0, 5.0, 3.0], [0.0, 1.0, 2.5], 0.4)
    assert p.at(-0.1) == (0.0, 0.0)
    assert p.at(0.2) == pytest.approx((1.0, 2.0 * 1.875 / 0.4), rel=1e-14)
    assert p.at(0.7) == pytest.approx((2.0, 0.0), abs=1e-14)  # hold
    assert p.at(1.2) == pytest.approx((3.5, 3.0 * 1.875 / 0.4), rel=1e-14)
    assert p.at(2.0) == pytest.approx((5.0, 0.0), abs=1e-14)
    assert p.at(2.7) == pytest.approx((4.0, -2.0 * 1.875 / 0.4), rel=1e-14)
    assert p.at(9.0) == pytest.approx((3.0, 0.0), abs=1e-14)
    check_rates(p, [0.1, 0.3, 1.05, 1.2, 1.37, 2.6, 2.8], 1e-7)
    for t in (0.0, 0.4, 1.0, 1.4, 2.5, 2.9):
        check_c1_at(p, t)
    touching = StepsProfile([1.0, 2.0], [0.0, 0.4], 0.4)  # ramps may touch
    assert touching.at(0.4) == pytest.approx((1.0, 0.0), abs=1e-14)


def test_steps_refusals():
    with pytest.raises(ValueError, match="times must increase"):
        StepsProfile([1.0, 2.0, 3.0], [0.0, 2.0, 1.0], 0.1)
    with pytest.raises(ValueError, match="overlap"):
        StepsProfile([1.0, 2.0], [0.0, 0.3], 0.4)
    with pytest.raises(ValueError, match="overlap"):
        StepsProfile([1.0, 2.0, 3.0], [0.0, 1.0, 1.2], 0.4)
    with pytest.raises(ValueError, match="equal lengths"):
        StepsProfile([1.0, 2.0], [0.0], 0.4)
    with pytest.raises(ValueError, match=r"times\[0\]"):
        StepsProfile([1.0, 2.0], [0.5, 2.0], 0.4)
    with pytest.raises(ValueError, match=r"levels\[1\]"):
        StepsProfile([1.0, -2.0], [0.0, 2.0], 0.4)
    with pytest.raises(ValueError, match="ramp_time"):
        StepsProfile([1.0], [0.0], 0.0)


def test_sinusoid():
    p = SinusoidProfile(10.0, 2.0, 1.5, 0.5)
    w = TWO_PI * 1.5
    assert p.at(-0.2) == (0.0, 0.0)
    assert p.at(0.0) == (0.0, 0.0)
    for t in (0.5, 0.7, 1.3, 4.1):
        assert p.at(t) == pytest.approx((10.0 + 2.0 * math.sin(w * t), 2.0 * w * math.cos(w * t)), rel=1e-13)
    s_half = 0.5
    assert p.at(0.25)[0] == pytest.approx(s_half * (10.0 + 2.0 * math.sin(w * 0.25)), rel=1e-14)
    check_rates(p, [0.02, 0.25, 0.49, 0.51, 1.0, 2.2], 1e-7)
    for t in (0.0, 0.5):
        check_c1_at(p, t)
    ts = np.linspace(0.5, 5.0, 2001)
    assert min(p.at(t)[0] for t in ts) == pytest.approx(8.0, rel=1e-4)  # never below mean - amplitude


def test_force_profiles_at_many_equal_at():
    t = np.concatenate([np.linspace(-1.0, 25.0, 2001), [0.0, 1.0, 5.0, 6.0]])
    for f in (RampHoldProfile(20.0, 1.0), StepsProfile([10.0, 20.0, 15.0], [0.0, 5.0, 10.0], 1.0),
              SinusoidProfile(20.0, 5.0, 0.5, 1.0)):
        np.testing.assert_allclose(f.at_many(t), [f.at(float(x))[0] for x in t], rtol=0, atol=1e-13)
        assert f.at_many(np.array([-0.5]))[0] == 0.0 and np.ptp(f.at_many(t)) > 5.0


def test_force_refusals():
    with pytest.raises(ValueError, match="amplitude"):
        SinusoidProfile(5.0, 5.0, 1.0, 0.5)
    with pytest.raises(ValueError, match="amplitude"):
        SinusoidProfile(5.0, 6.0, 1.0, 0.5)
    with pytest.raises(ValueError, match="amplitude"):
        SinusoidProfile(5.0, -1.0, 1.0, 0.5)
    with pytest.raises(ValueError, match="frequency"):
        SinusoidProfile(5.0, 1.0, 0.0, 0.5)
    with pytest.raises(ValueError, match="mean"):
        SinusoidProfile(float("nan"), 1.0, 1.0, 0.5)
    with pytest.raises(ValueError, match="force"):
        RampHoldProfile(float("inf"), 1.0)
    with pytest.raises(ValueError, match="ramp_time"):
        RampHoldProfile(5.0, -1.0)
