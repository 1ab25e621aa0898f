"""The arm's parameters from its logs: the data, least squares on the base parameters, and a
physically consistent estimate of all 65.

**The data** (`samples_of`): from a run folder, the joint angles (`measured.q` where the run
logged the sensors' view, else `plant_state`) and the torque (`measured.tau`, the drive's
measurement, else `actuation`, what drove the plant in a phased task, else
`controller.actuation`). Both are low-passed alike, without phase (a second-order Butterworth
run forward and backward, cut-off `CUTOFF` = 8 Hz: sixteen times the excitation's highest
harmonic; lower, the dry friction's step at a reversal is smeared, higher, the encoders' steps
differentiated twice bias the inertias low), the angles then differentiated twice by central
differences; the ends (`TRIM`) are dropped and a sample kept every `ROW_PERIOD`. Where the tool
touches (|wrench_D_W|'s force logged above `CONTACT`) the contact's joint torques J_D^T F are
added back:
Y theta = tau_motor + J_D^T F, F the environment's wrench on the tool at D.

**Least squares**: beta minimising the residual, each joint's rows weighted by the inverse of its
residual's spread in a first, unweighted fit, a joint's equation left out where the joint
reverses (|qdot_j| < REVERSAL). The standard deviations are Newey and West's (Econometrica 1987):
the low-pass makes neighbouring rows' residuals alike, over about 1 / CUTOFF, so the covariance
sums the residuals' products over that many lags (Bartlett weights) instead of taking them
independent, which would understate it about twofold (tests/test_ident.py).

**Physically consistent**: theta (65) minimising |W theta - tau|^2 (weighted as above) plus a pull
toward the prior, subject to each link's pseudo-inertia [[tr(I)/2 1 - I, h], [h^T, m]] being
positive semidefinite (Wensing, Kim and Slotine, "Linear matrix inequalities for physically
consistent inertial parameter identification", RA-L 2017) and the rotor inertia and the friction
nonnegative: a semidefinite program in Drake's MathematicalProgram, solved by Clarabel.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..common.arm import JOINT_NAMES, NUM_JOINTS
from ..model.inertial import N_PER_LINK
from ..model.world import make_arm_plant, tip_frame_name
from .base import BaseParameters
from .model import COULOMB, NUM_PARAMETERS, ROTOR, VISCOUS, ArmRegressor

CUTOFF = 8.0
"""The zero-phase low-pass's cut-off [Hz] (docs/identification.md: 8 to 10 Hz fit best)."""
TRIM = 0.5
"""What is dropped at each end of a log [s] (the filter's start and end)."""
ROW_PERIOD = 0.01
"""A sample kept every so many seconds [s] (every tenth of a 1 ms log)."""
MIN_ROWS = 50
"""The fewest samples a log must leave after its ends are dropped."""
CONTACT = 2.0
"""|wrench_D_W|'s force [N] above which the contact's torques are added back (below it, in the
air, the tared sensor reads the tool's own inertia, some tenths of a newton)."""
REVERSAL = 0.05
"""|qdot_j| [rad/s] below which joint j's equation is left out of the fit: around a reversal the
dry friction steps faster than the low-pass can follow, and its smoothed step would bias the
friction's estimate."""


def butterworth(x: np.ndarray, dt: float, cutoff: float | None = None) -> np.ndarray:
    """x (n x k) low-passed by a second-order Butterworth forward then backward (zero phase), at
    cutoff [Hz] (default CUTOFF)."""
    cutoff = CUTOFF if cutoff is None else float(cutoff)
    wc = math.tan(math.pi * cutoff * dt)  # the bilinear transform's pre-warped cut-off
    k = wc * wc + math.sqrt(2.0) * wc + 1.0
    b = np.array([wc * wc, 2 * wc * wc, wc * wc]) / k
    a1, a2 = 2.0 * (wc * wc - 1.0) / k, (wc * wc - math.sqrt(2.0) * wc + 1.0) / k

    def one_way(u):
        y = np.empty_like(u)
        y[0] = y[1] = u[0]
        for n in range(2, len(u)):
            y[n] = b[0] * u[n] + b[1] * u[n - 1] + b[2] * u[n - 2] - a1 * y[n - 1] - a2 * y[n - 2]
        return y

    x = np.asarray(x, float)
    pad = min(len(x) - 1, int(1.0 / (cutoff * dt)))  # the ends mirrored, so the filter starts settled
    ext = np.concatenate([2 * x[0] - x[pad:0:-1], x, 2 * x[-1] - x[-2:-pad - 2:-1]])
    return one_way(one_way(ext)[::-1])[::-1][pad:pad + len(x)]


@dataclass
class Samples:
    """States and torques of one or more logs, ready for the regressor."""

    q: np.ndarray
    qdot: np.ndarray
    qddot: np.ndarray
    tau: np.ndarray
    """Y theta at each state: the motor's torque plus the contact's (n x 5)."""
    source: str = ""

    def __len__(self) -> int:
        return len(self.q)


def contact_torques(scenario, q: np.ndarray, wrench_D_W: np.ndarray) -> np.ndarray:
    """J_D(q)^T F (n x 5): the joint torques of the environment's wrench on the tool at D."""
    plant = make_arm_plant(scenario)
    context = plant.CreateDefaultContext()
    from pydrake.multibody.tree import JacobianWrtVariable

    frame, world = plant.GetFrameByName(tip_frame_name(scenario)), plant.world_frame()  # D, where the wrench is
    out = np.zeros((len(q), NUM_JOINTS))
    for k in np.flatnonzero(np.linalg.norm(wrench_D_W[:, 3:], axis=1) > CONTACT):
        plant.SetPositions(context, q[k])
        J = plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, frame, np.zeros(3), world, world)
        out[k] = J.T @ wrench_D_W[k]
    return out


def samples_of(run_dir, scenario) -> Samples:
    """The samples of a run folder (the module's docstring). Raises ValueError naming what the
    log lacks: a signal, samples enough, a rate the low-pass fits."""
    from ..runs.run_folder import load_run

    log = load_run(Path(run_dir))
    where = f"run folder '{run_dir}'"
    angles = next((k for k in ("measured.q", "plant_state") if k in log), None)
    torque = next((k for k in ("measured.tau", "actuation", "controller.actuation") if k in log), None)
    clock = "measured.t" if angles == "measured.q" and "measured.t" in log else "t"  # a wire's samples: their own
    if clock not in log or angles is None:
        raise ValueError(f"{where}: no joint angles logged (measured.q or plant_state, with t)")
    if torque is None:
        raise ValueError(f"{where}: no joint torques logged (measured.tau, actuation or controller.actuation)")
    t = np.asarray(log[clock], float)
    if len(t) < 3:
        raise ValueError(f"{where}: {len(t)} samples, too few to identify from")
    dt = float(np.median(np.diff(t)))
    if not CUTOFF * dt < 0.4:
        raise ValueError(f"{where}: a sample every {dt:g} s ({1 / dt:.3g} Hz); the low-pass at {CUTOFF:g} Hz needs "
                         f"{CUTOFF / 0.4:g} Hz or more (log_period, hardware.control_period)")
    keep = np.flatnonzero((t >= t[0] + TRIM) & (t <= t[-1] - TRIM))[::max(1, round(ROW_PERIOD / dt))]
    if len(keep) < MIN_ROWS:
        raise ValueError(f"{where}: {t[-1] - t[0]:.2f} s of log leaves {len(keep)} samples once {TRIM:g} s is dropped "
                         f"at each end; allowed {MIN_ROWS} or more (a log of {2 * TRIM + MIN_ROWS * ROW_PERIOD:g} s "
                         "or longer)")
    q = np.asarray(log[angles], float)[:, :NUM_JOINTS]
    tau = np.asarray(log[torque], float)
    wrench = "measured.wrench_D_W" if clock == "measured.t" else "wrench_D_W"  # on the same clock as q
    if wrench in log:
        tau = tau + contact_torques(scenario, q, np.asarray(log[wrench], float))
    qf, tf = butterworth(q, dt), butterworth(tau, dt)
    qdot = np.gradient(qf, dt, axis=0)
    qddot = np.gradient(qdot, dt, axis=0)
    return Samples(qf[keep], qdot[keep], qddot[keep], tf[keep], str(run_dir))


def join(samples: list[Samples]) -> Samples:
    return Samples(*(np.vstack([getattr(s, f) for s in samples]) for f in ("q", "qdot", "qddot", "tau")),
                   source=", ".join(s.source for s in samples))


@dataclass
class Estimate:
    """What `least_squares` and `consistent` found."""

    beta: np.ndarray
    """The base parameters."""
    beta_std: np.ndarray | None
    theta: np.ndarray | None = None
    """All 65 (the consistent estimate)."""
    solve_time: float = 0.0
    solver: str = ""


def _weights(W: np.ndarray, tau: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Each row's weight: the inverse of its joint's residual spread at x."""
    r = (W @ x - tau).reshape(-1, NUM_JOINTS)
    sigma = np.sqrt(np.mean(r**2, axis=0))
    sigma = np.where(sigma > 0, sigma, 1.0)
    return np.tile(1.0 / sigma, len(r))


def least_squares(regressor: ArmRegressor, base: BaseParameters, data: Samples) -> tuple[Estimate, np.ndarray]:
    """The weighted least-squares base parameters and their standard deviations; also the row
    weights (for `consistent`; 0 for a joint's equation around its reversals, REVERSAL)."""
    Wb = base.columns(regressor.stack(data.q, data.qdot, data.qddot))
    tau = data.tau.reshape(-1)
    moving = np.abs(data.qdot) >= REVERSAL
    still = [JOINT_NAMES[j] for j in range(NUM_JOINTS) if moving[:, j].sum() < base.count / NUM_JOINTS]
    if still:
        raise ValueError(f"the runs move the {', '.join(still)} joint(s) too little (|qdot| >= {REVERSAL:g} rad/s at "
                         "too few samples) to identify their friction and inertia: an excitation moves every joint")
    used = moving.reshape(-1).astype(float)
    beta0, *_ = np.linalg.lstsq(Wb * used[:, None], tau * used, rcond=None)
    w = _weights(Wb, tau, beta0) * used
    X = Wb * w[:, None]
    rank = np.linalg.matrix_rank(X)
    if rank < base.count:
        raise ValueError(f"the runs excite {rank} of the {base.count} base parameters: more motion, or another "
                         "excitation (`scorbot-drake excite`)")
    beta, *_ = np.linalg.lstsq(X, tau * w, rcond=None)
    r = (Wb @ beta - tau) * w
    return Estimate(beta, newey_west_std(X, r, lags=math.ceil(1.0 / (CUTOFF * ROW_PERIOD)))), w


def newey_west_std(X: np.ndarray, r: np.ndarray, lags: int) -> np.ndarray:
    """The standard deviations of least squares' X beta = y from its residuals r, the rows of one
    sample (NUM_JOINTS each) together, correlated over up to `lags` samples (Bartlett weights)."""
    g = (X * r[:, None]).reshape(-1, NUM_JOINTS, X.shape[1]).sum(axis=1)  # each sample's score
    S = g.T @ g
    for lag in range(1, min(lags, len(g) - 1) + 1):
        C = g[lag:].T @ g[:-lag]
        S += (1.0 - lag / (lags + 1.0)) * (C + C.T)
    A = np.linalg.inv(X.T @ X)
    dof = len(g) * NUM_JOINTS / max(1.0, len(g) * NUM_JOINTS - X.shape[1])
    return np.sqrt(np.maximum(np.diag(A @ S @ A), 0.0) * dof)


def pseudo_inertia(phi) -> np.ndarray:
    """The 4 x 4 pseudo-inertia of one link's 10 parameters (symbolic or numeric entries)."""
    m, hx, hy, hz, Ixx, Iyy, Izz, Ixy, Ixz, Iyz = phi
    tr = 0.5 * (Ixx + Iyy + Izz)
    return np.array([[tr - Ixx, -Ixy, -Ixz, hx], [-Ixy, tr - Iyy, -Iyz, hy], [-Ixz, -Iyz, tr - Izz, hz],
                     [hx, hy, hz, m]])


def consistent(regressor: ArmRegressor, base: BaseParameters, data: Samples, prior: np.ndarray, weights: np.ndarray,
               pull: float = 1e-6, known=None) -> Estimate:
    """The physically consistent theta (the module's docstring). pull: the prior's weight, relative
    to the data's, on each parameter's deviation scaled by the prior's size. known: link index ->
    the 10 parameters of a known body in that link's group (the tool beyond the F/T sensor in the
    roll group), which the link's own pseudo-inertia leaves out."""
    known = known or {}
    from pydrake.solvers import ClarabelSolver, MathematicalProgram

    W = regressor.stack(data.q, data.qdot, data.qddot) * weights[:, None]
    tau = data.tau.reshape(-1) * weights
    Q, b = W.T @ W, W.T @ tau
    scale = np.maximum(np.abs(prior), 1e-3)
    D = pull * np.trace(Q) / NUM_PARAMETERS / scale**2 * np.mean(scale**2)
    prog = MathematicalProgram()
    theta = prog.NewContinuousVariables(NUM_PARAMETERS, "theta")
    prog.AddQuadraticCost(2 * (Q + np.diag(D)), -2 * (b + D * prior), theta, is_convex=True)
    for i in range(len(theta[:ROTOR.start]) // N_PER_LINK):
        group = theta[N_PER_LINK * i: N_PER_LINK * (i + 1)]
        own = [x - float(c) for x, c in zip(group, known[i])] if i in known else group
        prog.AddLinearMatrixInequalityConstraint(pseudo_inertia(own))
    for part in (ROTOR, VISCOUS, COULOMB):
        prog.AddBoundingBoxConstraint(0.0, np.inf, theta[part])
    solver = ClarabelSolver()
    started = time.perf_counter()
    result = solver.Solve(prog)
    elapsed = time.perf_counter() - started
    if not result.is_success():
        raise RuntimeError(f"the consistent estimate did not solve: {result.get_solution_result()}")
    x = result.GetSolution(theta)
    return Estimate(base.of(x), None, x, elapsed, "Clarabel")


def prediction_errors(regressor: ArmRegressor, data: Samples, predict) -> list[float]:
    """Per joint, the RMS of (predicted - logged) torque in % of the logged torque's RMS;
    predict(W) gives the predicted torques (stacked) from the full regressor."""
    W = regressor.stack(data.q, data.qdot, data.qddot)
    pred = np.asarray(predict(W)).reshape(-1, NUM_JOINTS)
    err = np.sqrt(np.mean((pred - data.tau) ** 2, axis=0))
    ref = np.sqrt(np.mean(data.tau**2, axis=0))
    return [float(100.0 * e / r) if r > 0 else math.nan for e, r in zip(err, ref)]


def pseudo_inertia_eigenvalues(theta, known=None) -> list[list[float]]:
    """Each link's own pseudo-inertia's eigenvalues, known bodies left out (all >= 0: physically
    consistent)."""
    known = known or {}
    return [np.linalg.eigvalsh(pseudo_inertia(np.asarray(theta[N_PER_LINK * i: N_PER_LINK * (i + 1)], float)
                                              - np.asarray(known.get(i, np.zeros(N_PER_LINK))))).tolist()
            for i in range(ROTOR.start // N_PER_LINK)]


__all__ = ["CUTOFF", "MIN_ROWS", "ROW_PERIOD", "TRIM", "Estimate", "Samples", "butterworth", "consistent",
           "contact_torques", "join", "least_squares", "newey_west_std", "prediction_errors", "pseudo_inertia",
           "pseudo_inertia_eigenvalues", "samples_of"]
