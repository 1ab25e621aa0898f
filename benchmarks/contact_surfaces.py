"""Friction on curved contact surfaces: does T/N stay mu = 0.2 on scorbot_drake.model.surfaces' bodies?

    python benchmarks/contact_surfaces.py            # every case, writes benchmarks/contact_surfaces.json
    python benchmarks/contact_surfaces.py --quick    # 3 cases (< 60 s); writes only with --out FILE
    python benchmarks/contact_surfaces.py --only REGEX [--out FILE]   # the cases whose name matches

What is measured. A tip slides over a compliant hydroelastic body (the Drake shape and pose of a
`PlaneSurface`, `SphereSurface` or `CylinderSurface`, from `shape_and_pose()`), pressed at N = 10 N and slid
at 0.03 and then 0.1 m/s, with Coulomb mu = 0.2 on both geometries. The plant is the project's:
MultibodyPlantConfig(time_step=0.001, contact_model='hydroelastic', discrete_contact_approximation=
'lagged' unless a case says 'sap'), Hunt-Crossley dissipation 10 s/m and relaxation_time 0 on both
geometries. The world-frame contact force on the tip, f (the sum of ContactResults'
hydroelastic_contact_info F_Ac_W, signed for the tip's body), is split along the body's outward
normal n = surface.gradient(p): N = f . n, T = |f - N n|, and the ratio reported is
mean(T) / mean(N) over the last 0.5 s of a 1.0 s run (press ramp 0.15 s, speed ramp 0.15 s, so
the window is steady sliding). n is taken at the tip's point (`tn`: the pad's face centre, whose
normal the controller holds; the ball's centre, whose gradient is the normal at the ball's
contact point on the sphere and cylinder, and the plane's everywhere), and also at the contact
surface's area-weighted centroid (`tn_centroid`).
Reported for each case and speed: tn, tn_centroid, N mean / min / std over the window, steps with
no contact or N <= 0 (`lost_steps`), the mean sliding speed, the mean contact area, the tip's
interpenetration into the body at its point (`depth_mm`: -phi(face centre), or r - phi(ball
centre); what a position constraint h = phi - rho would read under load), for the pad the angle
between its normal and the surface's (`pad_tilt_error_deg`), and us per
plant step: the whole rig diagram timed in one Simulator.AdvanceTo(1.0) from a fresh context
(`us_per_step`), of which the rig's Python controller is timed alone (`us_controller`, its
output evaluated on a context 2000 times) and `us_plant` = the difference.

The rig (one design for both tips, written here; the package's contact_rig is the flat-table one).
A slider body of 2 kg (rotational inertia 0.01 kg m^2) hangs on prismatic joints along world x, y
and z (helper bodies 10 g), and for the flat pad on a revolute joint about world y at the pad's
face centre (so a planar pitch rig: every path of the pad here has its normals in the x-z plane).
Everything is driven by actuator forces from one explicit controller evaluated at every plant step:
- along the body's normal n at the tip's current point: a force -N(t) n (N ramps to 10 N), plus
  damping 100 N s/m on the normal velocity relative to the reference's;
- in the tangent plane (I - n n^T): a PD on a reference point moving along the path at the speed
  (Kp 2e4 N/m, Kd 400 N s/m), plus the reference's acceleration and gravity fed forward, so the
  contact force is, in steady sliding, N along n and the friction the slip makes;
- the pad's pitch: a PD (200 N m/rad, critically damped) on the pitch of n at the pad's current
  face centre, with the path's normal rate fed forward, so the pad is held normal to the surface;
- the ball tip is held at a fixed orientation (pointing down, the slider has no rotation joint),
  so its contact normal is tilted from the tool axis by the path's tilt.
The reference point runs on the surface (the pad's face centre) or on surface.offset(r) (the
ball's centre), written in the surface's (u, v) coordinates through `point(uv)`.

Paths (s = arc length of the reference point, 0.0775 m at 0.1 m/s):
- plane: a straight line along x on the table plane z = 0 (and, for two balls, on a plane
  tilted 25 deg about y, along its downhill direction);
- cylinder R 0.08, axis along y: 'axis' a generator (a straight line along the axis) at the top
  (pad), or tilted 25 deg from vertical (ball; one pad case); 'arc' round the arc in the x-z plane
  over the top (pad; it pitches by up to +-29 deg at 0.1 m/s); balls are not run round the arc;
- sphere R 0.1: 'great' a great-circle arc over the top in the x-z plane (pad, +-23 deg); 'lat25' the
  circle of latitude whose normals tilt 25 deg from vertical (ball: constant tilt, slip horizontal);
  'meridian' a great-circle arc through the 25 deg point, down the slope (ball).

Cases: the pad held normal on each surface (body resolution hints 2, 5, 10 mm, E 1e6/1e7, sap),
and held 0.5 deg off normal on purpose (what an orientation error costs);
ball tips rigid and compliant, radius 5, 10, 15, 20 mm, ball resolution hints 1-5 mm, ball E
1e5 - 1e8, body hints 2, 5, 10 mm and body E 1e6 / 1e7, lagged vs sap, on the plane, the sphere
and the cylinder; one case with Hunt-Crossley 1 s/m (not a candidate: it shows the mechanism). The JSON holds, per case, its settings and both speeds' results, and the recommended
ball tip: the cheapest (us/step on the sphere) whose tn is within 5% of mu on the plane, the sphere
and the cylinder at both speeds, if one is.

A case takes 2-12 s (a 2 mm hint on the 0.1 m sphere takes ~6 s to mesh); the full run ~7 min.

Findings (Drake 1.51.1; the JSON has the numbers). The pad held normal gives 0.2000 on the plane and
along the cylinder's axis, 0.2003-0.2013 round the cylinder's arc and over the sphere (0.1994-0.2000
with n at the centroid); held 0.5 deg off normal it gives 0.191-0.193. A ball's excess over mu grows
about linearly with speed and with the slope spread of the contact surface: Hunt-Crossley's
(1 + d v_n) raises the pressure on the ball's leading side (d 1 s/m instead of 10 cuts the rigid
10 mm ball's excess at 0.1 m/s from 0.047 to 0.017; the rest is the step's own lag). Rigid balls
(5-20 mm) and compliant balls as stiff as the body fail at 0.1 m/s everywhere; a compliant ball whose
pressure gradient E_ball / r is at most about half the body's (E / R for the sphere and cylinder,
E / (thickness / 2) for a box) flattens the contact surface and passes: r 20 mm, E 1e6, hint 4 mm
is within 2.2% on the plane, sphere and cylinder at both speeds, at 2-2.7 mm of interpenetration.
Tilt alone (a tilted plane) and the slip's direction on the sphere change nothing; a body of E 1e6
makes every ball fail but a 1e5 one; the body's hint changes cost, not T/N; 'sap' (relaxation 0)
roughly halves a ball's excess.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import math
import platform
import re
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import pydrake
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Mesh,
    ProximityProperties,
)
from pydrake.geometry import Sphere as DrakeSphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    CoulombFriction,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import (
    PrismaticJoint,
    RevoluteJoint,
    SpatialInertia,
    UnitInertia,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from scorbot_drake.model.surfaces.cylinder import CylinderSurface
from scorbot_drake.model.surfaces.plane import PlaneSurface
from scorbot_drake.model.surfaces.sphere import SphereSurface

REPO = Path(__file__).resolve().parent.parent
PAD_MESH = REPO / "models" / "tip_pad.obj"
DEFAULT_OUT = REPO / "benchmarks" / "contact_surfaces.json"




MU = 0.2
NORMAL_FORCE = 10.0
SPEEDS = (0.03, 0.1)
DT = 0.001
DURATION = 1.0
WINDOW = 0.5
T_PRESS = 0.15
T_RAMP = 0.15
DISSIPATION = 10.0
SLIDER_MASS = 2.0
SLIDER_INERTIA = 0.01  # kg m^2 about the slider's origin
HELPER_MASS = 0.01
GRAVITY = 9.81
TILT = math.radians(25.0)

SPHERE = dict(kind="sphere", center=(0.35, 0.0, 0.1), radius=0.1)
CYLINDER = dict(kind="cylinder", point=(0.35, 0.0, 0.08), axis=(0.0, 1.0, 0.0), radius=0.08, length=0.4)
PLANE = dict(kind="plane", point=(0.35, 0.0, 0.0), normal=(0.0, 0.0, 1.0))
PLANE_TILTED = dict(kind="plane", point=(0.35, 0.0, 0.0), normal=(math.sin(TILT), 0.0, math.cos(TILT)))


def make_surface(spec: dict):
    k = spec["kind"]
    if k == "plane":
        return PlaneSurface(spec["point"], spec["normal"])
    if k == "sphere":
        return SphereSurface(center=spec["center"], radius=spec["radius"])
    if k == "cylinder":
        return CylinderSurface(point=spec["point"], axis=spec["axis"], radius=spec["radius"], length=spec["length"])
    raise ValueError(f"surface kind {k!r} is out of range: allowed 'plane', 'sphere', 'cylinder'")


@dataclass
class Case:
    name: str
    group: str  # "pad" or "ball"
    surface: dict
    path: str  # "line", "cyl_axis", "cyl_arc", "great", "lat25", "meridian"
    tip: str = "pad"  # "pad" or "ball"
    radius: float = 0.0  # ball radius [m]
    tip_compliant: bool = False
    tip_hint: float = 0.002  # ball's resolution hint [m]
    tip_E: float = 1e7  # compliant ball's hydroelastic modulus [Pa]
    body_hint: float = 0.005  # the body's resolution hint [m] (a Box ignores it)
    body_E: float = 1e7
    approx: str = "lagged"
    dissipation: float = DISSIPATION  # Hunt-Crossley, on both geometries [s/m]
    tilt_deg: float = 0.0  # the path's tilt of the normal from vertical, for cyl_axis
    pitch_error_deg: float = 0.0  # the pad held this much off normal (pitched about y), on purpose
    note: str = ""


# --------------------------------------------------------------------------------------------
# geometry and path


def _props(compliant: bool, hint: float, E: float, dissipation: float) -> ProximityProperties:
    p = ProximityProperties()
    if compliant:
        AddCompliantHydroelasticProperties(hint, E, p)
    else:
        AddRigidHydroelasticProperties(hint, p)
    AddContactMaterial(dissipation=dissipation, friction=CoulombFriction(MU, MU), properties=p)
    p.AddProperty("material", "relaxation_time", 0.0)
    return p


class PathRef:
    """The reference point's path p(s) (s its arc length) on the surface offset by rho."""

    def __init__(self, surface, rho: float, kind: str, tilt: float = 0.0):
        self.surface = surface
        self.off = surface.offset(rho) if rho > 0 else surface
        self.kind, self.tilt = kind, tilt
        self.s0 = -0.04  # the path starts 40 mm before its nominal point

    def uv(self, s: float) -> np.ndarray:
        s = s + self.s0
        k = self.kind
        if k == "line":  # a plane's (u, v): along e_u
            return np.array([s, 0.0])
        if k == "cyl_axis":  # along the axis, on the generator at angle tilt from the top
            return np.array([s, self.off.R * self.tilt])
        if k == "cyl_arc":  # round the arc, over the top
            return np.array([0.0, s])
        Rc = self.off.R
        if k == "great":  # the sphere's chart is orthographic: (u, v) = horizontal offsets
            return np.array([Rc * math.sin(s / Rc), 0.0])
        if k == "meridian":  # down the slope through the point tilted by TILT (at s = 0)
            a = TILT + s / Rc
            return np.array([Rc * math.sin(a), 0.0])
        if k == "lat25":  # the circle of latitude at polar angle TILT, from the -y side towards +x
            rho = Rc * math.sin(TILT)
            a = s / rho - math.pi / 2
            return np.array([rho * math.cos(a), rho * math.sin(a)])
        raise ValueError(f"path {k!r} is out of range")

    def p(self, s: float) -> np.ndarray:
        return self.off.point(self.uv(s))[0]

    def ref(self, s: float, sd: float, sdd: float, h: float = 1e-5):
        """(p, p_dot, p_ddot) at arc length s moving at sd, sdd (derivatives in s by differences)."""
        p0, pp, pm = self.p(s), self.p(s + h), self.p(s - h)
        ps = (pp - pm) / (2 * h)
        pss = (pp - 2 * p0 + pm) / (h * h)
        return p0, ps * sd, pss * sd * sd + ps * sdd

    def pitch_rate(self, s: float, h: float = 1e-5) -> float:
        """d(pitch of the surface normal)/ds along the path (pitch = atan2(n_x, n_z))."""
        n1, n0 = self.surface.gradient(self.p(s + h)), self.surface.gradient(self.p(s - h))
        return (math.atan2(n1[0], n1[2]) - math.atan2(n0[0], n0[2])) / (2 * h)


class RigController(LeafSystem):
    """Actuator forces [F_x, F_y, F_z (, tau_pitch)] from the rig's state: see the module docstring."""

    def __init__(self, surface, path: PathRef, ball_radius: float, pad: bool, pitch_error: float = 0.0):
        super().__init__()
        self.pitch_error = pitch_error
        self.nq = 4 if pad else 3
        self._state = self.DeclareVectorInputPort("state", 2 * self.nq)
        self.DeclareVectorOutputPort("u", self.nq, self._calc)
        self.surface, self.path, self.r, self.pad = surface, path, ball_radius, pad
        self.speed = SPEEDS[0]
        self.kp, self.kd, self.cn = 2e4, 400.0, 100.0
        self.kr = 200.0
        self.dr = 2.0 * math.sqrt(self.kr * SLIDER_INERTIA)
        nh = 3 if pad else 2  # helper bodies: gx, gy (, gz)
        # mass each prismatic actuator moves: x all, y all but gx, z the slider (and gz)
        self.mass = np.array([SLIDER_MASS + nh * HELPER_MASS, SLIDER_MASS + (nh - 1) * HELPER_MASS,
                              SLIDER_MASS + (nh - 2) * HELPER_MASS])

    def s_of_t(self, t: float):
        v = self.speed
        if t <= T_PRESS:
            return 0.0, 0.0, 0.0
        tau = t - T_PRESS
        if tau < T_RAMP:
            return 0.5 * v * tau * tau / T_RAMP, v * tau / T_RAMP, v / T_RAMP
        return 0.5 * v * T_RAMP + v * (tau - T_RAMP), v, 0.0

    def tip_point(self, q) -> np.ndarray:
        """The controlled point: the pad's face centre (the slider origin) or the ball's centre."""
        p = np.array(q[:3], float)
        if not self.pad:
            p[2] += self.r
        return p

    def _calc(self, context, out):
        t = context.get_time()
        x = self._state.Eval(context)
        q, v = x[: self.nq], x[self.nq:]
        p, pv = self.tip_point(q), v[:3]
        n = self.surface.gradient(p)
        s, sd, sdd = self.s_of_t(t)
        pr, vr, ar = self.path.ref(s, sd, sdd)
        N = NORMAL_FORCE * min(1.0, t / T_PRESS)
        Pt = np.eye(3) - np.outer(n, n)
        F = Pt @ (self.kp * (pr - p) + self.kd * (vr - pv)) - N * n - self.cn * float((pv - vr) @ n) * n
        F = F + self.mass * ar
        F[2] += self.mass[2] * GRAVITY
        if self.pad:
            pitch_d = math.atan2(n[0], n[2]) + self.pitch_error
            tau = self.kr * (pitch_d - q[3]) + self.dr * (self.path.pitch_rate(s) * sd - v[3])
            out.SetFromVector([F[0], F[1], F[2], tau])
        else:
            out.SetFromVector(F)


@dataclass
class Rig:
    diagram: object
    plant: object
    controller: RigController
    tip_id: object
    build_s: float


def build_rig(case: Case) -> Rig:
    t0 = time.perf_counter()
    surface = make_surface(case.surface)
    builder = DiagramBuilder()
    cfg = MultibodyPlantConfig(time_step=DT, contact_model="hydroelastic", discrete_contact_approximation=case.approx)
    plant, _ = AddMultibodyPlant(cfg, builder)
    shape, X_WS = surface.shape_and_pose()
    plant.RegisterCollisionGeometry(plant.world_body(), X_WS, shape, "body",
                                    _props(True, case.body_hint, case.body_E, case.dissipation))
    pad = case.tip == "pad"
    helper = SpatialInertia(HELPER_MASS, np.zeros(3), UnitInertia.SolidSphere(0.01))
    helpers = [plant.AddRigidBody(n, helper) for n in (["gx", "gy", "gz"] if pad else ["gx", "gy"])]
    k = SLIDER_INERTIA / SLIDER_MASS
    slider = plant.AddRigidBody("slider", SpatialInertia(SLIDER_MASS, np.zeros(3), UnitInertia(k, k, k)))
    frames = [plant.world_frame()] + [b.body_frame() for b in helpers] + [slider.body_frame()]
    for i, axis in enumerate(np.eye(3)):
        plant.AddJointActuator(f"a{i}", plant.AddJoint(PrismaticJoint(f"p{i}", frames[i], frames[i + 1], axis)))
    if pad:
        plant.AddJointActuator("a3", plant.AddJoint(RevoluteJoint("pitch", frames[3], frames[4], [0.0, 1.0, 0.0])))
        # As on the URDF's tool: mesh z into the pad, its face at the body origin.
        tip_id = plant.RegisterCollisionGeometry(slider, RigidTransform(), Mesh(str(PAD_MESH)), "tip",
                                                 _props(False, 1.0, 0.0, case.dissipation))
        rho = 0.0
    else:
        rho = case.radius
        tip_id = plant.RegisterCollisionGeometry(
            slider, RigidTransform([0.0, 0.0, rho]), DrakeSphere(rho), "tip",
            _props(case.tip_compliant, case.tip_hint, case.tip_E, case.dissipation))
    plant.Finalize()
    path = PathRef(surface, rho, case.path, math.radians(case.tilt_deg))
    ctrl = builder.AddSystem(RigController(surface, path, rho, pad, math.radians(case.pitch_error_deg)))
    builder.Connect(plant.get_state_output_port(), ctrl.get_input_port())
    builder.Connect(ctrl.get_output_port(), plant.get_actuation_input_port())
    diagram = builder.Build()
    diagram.CreateDefaultContext()  # the first context copies the hydroelastic meshes: count it here
    return Rig(diagram, plant, ctrl, tip_id, time.perf_counter() - t0)


def _initial_context(rig: Rig):
    ctx = rig.diagram.CreateDefaultContext()
    pc = rig.plant.GetMyMutableContextFromRoot(ctx)
    c = rig.controller
    p0 = c.path.p(0.0)
    if c.pad:
        n = c.surface.gradient(p0)
        rig.plant.SetPositions(pc, [p0[0], p0[1], p0[2], math.atan2(n[0], n[2]) + c.pitch_error])
    else:
        rig.plant.SetPositions(pc, [p0[0], p0[1], p0[2] - c.r])
    return ctx, pc


def slide(rig: Rig, speed: float) -> dict:
    c = rig.controller
    c.speed = speed
    ctx, pc = _initial_context(rig)
    sim = Simulator(rig.diagram, ctx)
    sim.Initialize()
    steps = int(round(DURATION / DT))
    first = int(round((DURATION - WINDOW) / DT)) + 1
    F, CEN, P, V, A, PITCH = [], [], [], [], [], []
    lost = 0
    for k in range(1, steps + 1):
        sim.AdvanceTo(k * DT)
        if k < first:
            continue
        cr = rig.plant.get_contact_results_output_port().Eval(pc)
        f, cen, area = np.zeros(3), np.zeros(3), 0.0
        for i in range(cr.num_hydroelastic_contacts()):
            info = cr.hydroelastic_contact_info(i)
            cs = info.contact_surface()
            f += (1.0 if cs.id_M() == rig.tip_id else -1.0) * info.F_Ac_W().translational()
            a = cs.total_area()
            cen += a * cs.centroid()
            area += a
        q, v = rig.plant.GetPositions(pc), rig.plant.GetVelocities(pc)
        p = c.tip_point(q)
        if area == 0.0:
            lost += 1
        F.append(f), CEN.append(cen / area if area > 0 else p), P.append(p), V.append(v[:3]), A.append(area)
        PITCH.append(q[3] if c.pad else 0.0)
    F, CEN, P, V = map(np.array, (F, CEN, P, V))
    res = {}
    for key, pts in (("tn", P), ("tn_centroid", CEN)):
        n = np.array([c.surface.gradient(x) for x in pts])
        N = np.einsum("ij,ij->i", F, n)
        T = np.linalg.norm(F - N[:, None] * n, axis=1)
        res[key] = float(np.mean(T) / np.mean(N)) if np.mean(N) > 0 else float("nan")
        if key == "tn":
            lost += int(np.sum((N <= 0) & (np.array(A) > 0)))
            # interpenetration of the tip into the body at the tip's point (the ball's lowest point
            # along n, or the pad's face centre) [mm], the offset a position constraint would see
            res["depth_mm"] = float(-1e3 * np.mean([c.surface.phi(x) - c.r for x in pts]))
            if c.pad:  # the pad's normal (body z, pitched by q[3]) against the surface's at its centre
                res["pad_tilt_error_deg"] = float(np.degrees(np.mean(
                    [math.atan2(m[0], m[2]) for m in n]) - np.mean(PITCH)))
            vt = V - np.einsum("ij,ij->i", V, n)[:, None] * n
            res.update(N_mean=float(np.mean(N)), N_min=float(np.min(N)), N_std=float(np.std(N)),
                       lost_steps=lost, speed=float(np.mean(np.linalg.norm(vt, axis=1))))
    res["area_mm2"] = float(np.mean(A) * 1e6)
    # The cost: the same run in one AdvanceTo from a fresh context (no Python loop in between).
    ctx2, _ = _initial_context(rig)
    sim2 = Simulator(rig.diagram, ctx2)
    sim2.Initialize()
    t0 = time.perf_counter()
    sim2.AdvanceTo(DURATION)
    res["us_per_step"] = 1e6 * (time.perf_counter() - t0) / steps
    # The rig's Python controller alone, on the final context (a new time each call: its output is
    # recomputed, the plant's state output it reads stays cached).
    cctx = c.GetMyMutableContextFromRoot(ctx2)
    port = c.get_output_port()
    n_calls = 2000
    t0 = time.perf_counter()
    for i in range(n_calls):
        ctx2.SetTime(DURATION + 1e-7 * (i + 1))
        port.Eval(cctx)
    res["us_controller"] = 1e6 * (time.perf_counter() - t0) / n_calls
    res["us_plant"] = res["us_per_step"] - res["us_controller"]
    return res


# --------------------------------------------------------------------------------------------
# the cases


def _pad(name, surface, path, **kw) -> Case:
    return Case(name=name, group="pad", surface=surface, path=path, **kw)


def _ball(name, surface, path, radius, compliant, tip_hint, tip_E=1e7, **kw) -> Case:
    kw.setdefault("tilt_deg", 25.0 if path == "cyl_axis" else 0.0)
    return Case(name=name, group="ball", surface=surface, path=path, tip="ball", radius=radius,
                tip_compliant=compliant, tip_hint=tip_hint, tip_E=tip_E, **kw)


SURF3 = (("plane", PLANE, "line"), ("sphere", SPHERE, "lat25"), ("cyl", CYLINDER, "cyl_axis"))


def all_cases() -> list[Case]:
    cs: list[Case] = []
    # 1. the flat pad held normal
    cs.append(_pad("pad plane", PLANE, "line"))
    for h in (0.002, 0.005, 0.010):
        cs.append(_pad(f"pad cyl axis (top) h{h*1e3:g}", CYLINDER, "cyl_axis", body_hint=h))
    cs.append(_pad("pad cyl axis (tilt 25) h5", CYLINDER, "cyl_axis", tilt_deg=25.0))
    for h in (0.002, 0.005, 0.010):
        cs.append(_pad(f"pad cyl arc h{h*1e3:g}", CYLINDER, "cyl_arc", body_hint=h))
    cs.append(_pad("pad cyl arc h5 E1e6", CYLINDER, "cyl_arc", body_E=1e6))
    cs.append(_pad("pad cyl arc h5 sap", CYLINDER, "cyl_arc", approx="sap"))
    for h in (0.002, 0.005, 0.010):
        cs.append(_pad(f"pad sphere great h{h*1e3:g}", SPHERE, "great", body_hint=h))
    cs.append(_pad("pad sphere great h5 E1e6", SPHERE, "great", body_E=1e6))
    cs.append(_pad("pad sphere great h5 sap", SPHERE, "great", approx="sap"))
    # what an orientation error of the pad costs (pitched +0.5 deg about y: its leading edge down)
    cs.append(_pad("pad plane pitched 0.5 deg off normal", PLANE, "line", pitch_error_deg=0.5))
    cs.append(_pad("pad sphere great h5 pitched 0.5 deg off normal", SPHERE, "great", pitch_error_deg=0.5))
    # 2. ball tips at a fixed orientation: the radius, rigid vs compliant, on the three bodies
    for sname, surf, path in SURF3:
        for r, h in ((0.005, 0.001), (0.010, 0.002), (0.020, 0.004)):
            cs.append(_ball(f"ball rigid r{r*1e3:g} h{h*1e3:g} {sname}", surf, path, r, False, h))
        for r, h in ((0.005, 0.001), (0.010, 0.002), (0.020, 0.004)):
            for E in (1e6, 1e7):
                cs.append(_ball(f"ball compliant E{E:.0e} r{r*1e3:g} h{h*1e3:g} {sname}", surf, path, r, True, h, E))
    # softer and larger compliant balls (the field of the ball flatter than the body's)
    for sname, surf, path in SURF3:
        cs.append(_ball(f"ball compliant E3e+05 r10 h2 {sname}", surf, path, 0.010, True, 0.002, 3e5))
        cs.append(_ball(f"ball compliant E1e+06 r15 h3 {sname}", surf, path, 0.015, True, 0.003, 1e6))
    # the ball's resolution hint (rigid and compliant r 10 mm, compliant r 20 mm, on the sphere)
    for h in (0.002, 0.005):
        cs.append(_ball(f"ball compliant E1e+06 r20 h{h*1e3:g} sphere", SPHERE, "lat25", 0.020, True, h, 1e6))
    for h in (0.001, 0.005):
        cs.append(_ball(f"ball rigid r10 h{h*1e3:g} sphere", SPHERE, "lat25", 0.010, False, h))
        cs.append(_ball(f"ball compliant E1e+06 r10 h{h*1e3:g} sphere", SPHERE, "lat25", 0.010, True, h, 1e6))
    # a compliant ball stiffer than the body
    cs.append(_ball("ball compliant E1e+08 r10 h2 plane", PLANE, "line", 0.010, True, 0.002, 1e8))
    cs.append(_ball("ball compliant E1e+08 r10 h2 sphere", SPHERE, "lat25", 0.010, True, 0.002, 1e8))
    # the body's resolution hint and modulus (sphere), the contact approximation
    for h in (0.002, 0.010):
        cs.append(_ball(f"ball rigid r10 h2 sphere body h{h*1e3:g}", SPHERE, "lat25", 0.010, False, 0.002,
                        body_hint=h))
        cs.append(_ball(f"ball compliant E1e+06 r10 h2 sphere body h{h*1e3:g}", SPHERE, "lat25", 0.010, True,
                        0.002, 1e6, body_hint=h))
    for h in (0.002, 0.010):
        cs.append(_ball(f"ball compliant E1e+06 r20 h4 sphere body h{h*1e3:g}", SPHERE, "lat25", 0.020, True,
                        0.004, 1e6, body_hint=h))
    cs.append(_ball("ball compliant E1e+06 r20 h4 sphere body E1e6", SPHERE, "lat25", 0.020, True, 0.004, 1e6,
                    body_E=1e6))
    cs.append(_ball("ball compliant E1e+05 r20 h4 sphere body E1e6", SPHERE, "lat25", 0.020, True, 0.004, 1e5,
                    body_E=1e6))
    cs.append(_ball("ball compliant E1e+06 r20 h4 sphere sap", SPHERE, "lat25", 0.020, True, 0.004, 1e6,
                    approx="sap"))
    cs.append(_ball("ball compliant E1e+06 r20 h4 sphere meridian", SPHERE, "meridian", 0.020, True, 0.004, 1e6))
    for sname, surf, path in SURF3[:2]:
        cs.append(_ball(f"ball rigid r10 h2 {sname} body E1e6", surf, path, 0.010, False, 0.002, body_E=1e6))
        cs.append(_ball(f"ball compliant E1e+05 r10 h2 {sname} body E1e6", surf, path, 0.010, True, 0.002, 1e5,
                        body_E=1e6))
        cs.append(_ball(f"ball compliant E1e+06 r10 h2 {sname} body E1e6", surf, path, 0.010, True, 0.002, 1e6,
                        body_E=1e6))
        cs.append(_ball(f"ball rigid r10 h2 {sname} sap", surf, path, 0.010, False, 0.002, approx="sap"))
        cs.append(_ball(f"ball compliant E1e+06 r10 h2 {sname} sap", surf, path, 0.010, True, 0.002, 1e6,
                        approx="sap"))
    # tilt without curvature, and the other direction of slip on the sphere
    cs.append(_ball("ball rigid r10 h2 plane tilted 25", PLANE_TILTED, "line", 0.010, False, 0.002))
    cs.append(_ball("ball compliant E1e+06 r10 h2 plane tilted 25", PLANE_TILTED, "line", 0.010, True, 0.002, 1e6))
    cs.append(_ball("ball rigid r10 h2 sphere meridian", SPHERE, "meridian", 0.010, False, 0.002))
    cs.append(_ball("ball compliant E1e+06 r10 h2 sphere meridian", SPHERE, "meridian", 0.010, True, 0.002, 1e6))
    # the mechanism: Hunt-Crossley dissipation (not the project's setting; for the explanation only)
    cs.append(_ball("ball rigid r10 h2 plane d1 (mechanism)", PLANE, "line", 0.010, False, 0.002, dissipation=1.0,
                    note="dissipation 1 s/m instead of 10: not a candidate, shows the cause"))
    return cs


QUICK = ("pad plane", "pad sphere great h5", "ball compliant E1e+06 r10 h2 sphere")


def run_case(case: Case) -> dict:
    out = {"case": asdict(case)}
    try:
        rig = build_rig(case)
        out["build_s"] = rig.build_s
        for v in SPEEDS:
            out[f"v{v:g}"] = slide(rig, v)
    except Exception as e:  # noqa: BLE001  a failure is a result too
        out["error"] = f"{type(e).__name__}: {str(e).splitlines()[0][:200]}"
    return out


def _within(r: dict, tol=0.05) -> bool:
    return "error" not in r and all(abs(r[f"v{v:g}"]["tn"] - MU) <= tol * MU and r[f"v{v:g}"]["lost_steps"] == 0
                                    for v in SPEEDS)


def recommend(results: dict) -> dict:
    """The ball tip (radius, rigid/compliant, hint, E) within 5% of mu on every body it was run on
    (plane, sphere and cylinder, lagged, the default body), the cheapest on the sphere."""
    by_tip: dict = {}
    for name, r in results.items():
        c = r["case"]
        if c["group"] != "ball" or c["approx"] != "lagged" or c["dissipation"] != DISSIPATION:
            continue
        if c["body_E"] != 1e7 or (c["surface"]["kind"] != "plane" and c["body_hint"] != 0.005):
            continue
        if c["path"] not in ("line", "lat25", "cyl_axis") or c["surface"] == PLANE_TILTED:
            continue
        key = (c["radius"], c["tip_compliant"], c["tip_hint"], c["tip_E"] if c["tip_compliant"] else None)
        by_tip.setdefault(key, {})[c["surface"]["kind"]] = (name, r)
    passing = []
    for key, rs in by_tip.items():
        if set(rs) >= {"plane", "sphere", "cylinder"} and all(_within(r) for _, r in rs.values()):
            cost = max(r[f"v{v:g}"]["us_per_step"] for v in SPEEDS for _, r in [rs["sphere"]])
            passing.append((cost, key, {k: n for k, (n, _) in rs.items()}))
    passing.sort(key=lambda x: x[0])
    return {
        "criterion": "|T/N - mu| <= 5% of mu at 0.03 and 0.1 m/s on the plane, sphere (lat25) and cylinder "
                     "(tilt 25), lagged, body E 1e7, body hint 5 mm; cheapest us/step on the sphere",
        "passing": [{"radius": k[0], "compliant": k[1], "tip_hint": k[2], "tip_E": k[3], "us_per_step_sphere": c,
                     "cases": names} for c, k, names in passing],
        "recommended": None if not passing else {"radius": passing[0][1][0], "compliant": passing[0][1][1],
                                                  "tip_hint": passing[0][1][2], "tip_E": passing[0][1][3]},
    }


def _drake_version() -> str:
    try:
        return importlib.metadata.version("drake")
    except Exception:  # noqa: BLE001
        return getattr(pydrake, "__version__", "?")


def _row(name: str, r: dict) -> str:
    if "error" in r:
        return f"{name:52s} failed: {r['error'][:70]}"
    a, b = r["v0.03"], r["v0.1"]
    return (f"{name:52s} {a['tn']:6.4f} {b['tn']:6.4f}  {a['tn_centroid']:6.4f} {b['tn_centroid']:6.4f} "
            f"{min(a['N_min'], b['N_min']):6.2f} {max(a['N_std'], b['N_std']):6.3f} {max(a['lost_steps'], b['lost_steps']):4d} "
            f"{a['area_mm2']:6.1f} {b['depth_mm']:5.2f} {0.5 * (a['us_per_step'] + b['us_per_step']):7.0f} "
            f"{0.5 * (a['us_plant'] + b['us_plant']):7.0f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help=f"only {', '.join(QUICK)}")
    ap.add_argument("--only", default=None, help="a regular expression on the case names")
    ap.add_argument("--out", default=None, help=f"JSON file (default {DEFAULT_OUT.name} for a full run)")
    ap.add_argument("--list", action="store_true", help="print the case names and exit")
    args = ap.parse_args(argv)
    cases = all_cases()
    if args.list:
        print("\n".join(c.name for c in cases))
        return 0
    if args.quick:
        cases = [c for c in cases if c.name in QUICK]
    if args.only:
        cases = [c for c in cases if re.search(args.only, c.name)]
    full = not (args.quick or args.only)
    out = Path(args.out) if args.out else (DEFAULT_OUT if full else None)
    print(f"{'case':52s} {'T/N at n(tip pt)':>13s}  {'T/N at n(centr)':>13s} {'N min':>6s} {'N std':>6s} "
          f"{'lost':>4s} {'mm2':>6s} {'depth':>5s} {'us/step':>7s} {'plant':>7s}")
    print(f"{'':52s} {'0.03':>6s} {'0.1':>6s}  {'0.03':>6s} {'0.1':>6s}")
    t_start = time.perf_counter()
    results = {}
    for case in cases:
        r = run_case(case)
        results[case.name] = r
        print(_row(case.name, r), flush=True)
    total = time.perf_counter() - t_start
    rec = recommend(results)
    print(f"total {total:.0f} s; recommended ball tip: "
          f"{rec['recommended'] or 'none (a full run has the plane, sphere and cylinder cases to choose from)'}")
    if out:
        doc = {
            "what": "T/N of a tip sliding on a compliant hydroelastic body (mu 0.2, N 10 N); see the module docstring",
            "settings": {"mu": MU, "normal_force": NORMAL_FORCE, "speeds": list(SPEEDS), "time_step": DT,
                         "duration": DURATION, "window": WINDOW, "hunt_crossley_dissipation": DISSIPATION,
                         "relaxation_time": 0.0, "slider_mass": SLIDER_MASS, "slider_inertia": SLIDER_INERTIA},
            "machine": {"cpus": __import__("os").cpu_count(), "platform": platform.platform(),
                        "python": platform.python_version(), "drake": _drake_version()},
            "total_wall_s": total,
            "recommendation": rec,
            "cases": results,
        }
        out.write_text(json.dumps(doc, indent=1))
        print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
