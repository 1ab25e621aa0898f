"""Nothing lost on a stop: a run's log written to its folder in pieces while it runs, and the
checks that end a run going wrong.

`Checkpointer` writes, every `period` of simulated time, the samples logged since its last piece
to DIR/checkpoint/log-NNNNN.npz and DIR/metrics.json with status "running" and the time reached,
each file written whole to a temporary name and renamed into place (a rename is atomic on one
file system, so a reader, or a SIGKILL, never meets half a file). A run that ends writes its
whole log as DIR/log.npz and removes the pieces; a run that is killed leaves them, and
`load_checkpoint` (which `plots.load_run`, and so `plot` and `report`, fall back on) joins them
into the log up to the last piece.

`RunChecks` looks at the same new samples: the normal force after the force ramp above
`checks.max_force` (default 10 x the largest lambda_d), the force error |lambda_d - lambda| above
`checks.max_force_error` (default 3 x the largest lambda_d: a learning law gone unstable), or the tool off the surface (lambda below
a tenth of lambda_d) for longer than `checks.max_contact_loss`, end the run with status "failed" and a reason that
names the time, the value and the key. The choice: a broken run stops and says so rather than
completing with a flag that a script reading only `status` would miss.
"""

from __future__ import annotations

import json
import math
import os
import shutil
from pathlib import Path

import numpy as np

CHECKPOINT_DIR = "checkpoint"


class WriteError(OSError):
    """A file of a run that could not be written: one line naming the file and the cause."""


def _atomic(path: Path, write) -> None:
    """write(tmp), then tmp renamed onto path: a reader sees the old file or the new one, never
    half of one; on a write error the tmp file is removed and a WriteError names path."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    except OSError as e:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise WriteError(f"could not write {path}: {e.strerror or e}") from e


def atomic_write_text(path: Path, text: str) -> None:
    _atomic(path, lambda tmp: tmp.write_text(text))


def atomic_savez(path: Path, compressed: bool = False, **arrays) -> None:
    def write(tmp):
        with open(tmp, "wb") as f:
            (np.savez_compressed if compressed else np.savez)(f, **arrays)

    _atomic(path, write)


def rewrite_in_place(path: Path, text: str) -> bool:
    """Overwrites an existing small file in its own blocks (no new file, so it works on a full
    disk where a rename-over cannot); False if even that fails."""
    try:
        with open(path, "r+") as f:
            f.write(text)
            f.truncate()
        return True
    except OSError:
        return False


class Checkpointer:
    """The log in pieces under out_dir/checkpoint, and a 'running' metrics.json beside it."""

    def __init__(self, out_dir: Path, meta: dict, head: dict):
        self.out_dir = Path(out_dir)
        self.dir = self.out_dir / CHECKPOINT_DIR
        if self.dir.exists():
            shutil.rmtree(self.dir)
        self.dir.mkdir(parents=True)
        self.meta = meta  # meta.* arrays, stored with the first piece
        self.head = head  # what metrics.json says of the run while it runs
        self.parts = 0
        self.last_t = 0.0  # the time the pieces written so far reach

    def write(self, chunk: dict, t: float) -> None:
        """Writes the samples of chunk (t and the signals, since the last piece) and the time; a
        WriteError (naming the file) if the disk refuses, the pieces before it kept."""
        if len(chunk.get("t", ())):
            arrays = dict(chunk, **(self.meta if self.parts == 0 else {}))
            atomic_savez(self.dir / f"log-{self.parts:05d}.npz", **arrays)
            self.parts += 1
            self.last_t = float(chunk["t"][-1])
        status = dict(self.head, status="running", stopped_at=float(t),
                      reason=f"the run was still going at its last checkpoint, t = {t:.3f} s")
        atomic_write_text(self.out_dir / "metrics.json", json.dumps(status, indent=2) + "\n")

    def remove(self) -> None:
        shutil.rmtree(self.dir, ignore_errors=True)


def load_checkpoint(run_dir) -> dict[str, np.ndarray] | None:
    """The log of a run that was killed, joined from its pieces; None if it has none."""
    parts = sorted((Path(run_dir) / CHECKPOINT_DIR).glob("log-*.npz"))
    if not parts:
        return None
    pieces = []
    for p in parts:
        with np.load(p) as f:
            pieces.append({k: f[k] for k in f.files})
    out = {}
    for key, value in pieces[0].items():
        if key.startswith("meta."):
            out[key] = value
        else:
            out[key] = np.concatenate([piece[key] for piece in pieces if key in piece])
    return out


class RunChecks:
    """Ends a run that goes wrong (see the module docstring): check(chunk) returns the reason, or ''."""

    def __init__(self, scenario):
        from ..task.config import make_force_profile, reference_duration
        from ..task.reference import TaskReference, task_plan

        profile = make_force_profile(scenario.task)
        T = reference_duration(TaskReference.timed(scenario))
        max_lambda_d = max(profile.at(t)[0] for t in np.linspace(0.0, T, 2001))
        c = scenario.checks
        self.max_force = c.max_force if c.max_force > 0 else 10.0 * max_lambda_d
        self.max_contact_loss = c.max_contact_loss
        self.max_force_error = c.max_force_error if c.max_force_error > 0 else 3.0 * max_lambda_d
        plan = task_plan(scenario)  # a phased task: the checks hold in its tracking
        self.after = plan.t_touch + scenario.task.force_ramp_time
        self.until = plan.t_track_end if plan.phased else math.inf
        self._lost_since = math.nan  # the time the tool left the surface, while it is off

    def check(self, chunk: dict) -> str:
        t = chunk.get("t")
        if t is None or not len(t) or "lambda" not in chunk:
            return ""
        lam = chunk["lambda"].ravel()
        late = (t > self.after) & (t <= self.until)  # contact and its force are the tracking's
        found = []  # (first sample, reason) of each limit passed; the earliest is the run's reason
        if self.max_force and late.any():
            k = np.flatnonzero(late & (lam > self.max_force))
            if k.size:
                i = k[0]
                found.append((i, f"the normal force reached {lam[i]:.1f} N at t = {t[i]:.3f} s, above checks.max_force "
                                 f"= {self.max_force:g} N (the contact bounces or the force loop is unstable)"))
        if self.max_force_error and late.any() and "reference.lambda_d" in chunk:
            err = chunk["reference.lambda_d"].ravel() - lam
            k = np.flatnonzero(late & (np.abs(err) > self.max_force_error))
            if k.size:
                i = k[0]
                found.append((i, f"the force error reached {err[i]:.1f} N at t = {t[i]:.3f} s, beyond "
                                 f"checks.max_force_error = {self.max_force_error:g} N (the force loop or the "
                                 "compensator's learning diverges)"))
        if found:
            return min(found, key=lambda f: f[0])[1]
        if self.max_contact_loss > 0:
            # Off the surface: the force below a tenth of the one asked for (a tared sensor
            # reads some 0.07 N of the tool's own inertia in the air, not 0).
            lam_d = chunk["reference.lambda_d"].ravel() if "reference.lambda_d" in chunk else np.ones_like(lam)
            for ti, off in zip(t[late], (lam < 0.1 * lam_d)[late]):
                if not off:
                    self._lost_since = math.nan
                    continue
                if math.isnan(self._lost_since):
                    self._lost_since = ti
                if ti - self._lost_since > self.max_contact_loss:
                    return (f"the tool left the surface at t = {self._lost_since:.3f} s and was off it for more than "
                            f"checks.max_contact_loss = {self.max_contact_loss:g} s")
        return ""


def check_loop_stability(scenario, reference=None) -> None:
    """Refuses, before a run, gains that the plant step cannot hold: the torque K_D L s is held
    over a step h, so joint j's velocity feedback is a discrete loop of gain h K_D,j / I_j, which
    must stay below 2 (I_j the joint's inertia at q(0), the mass matrix's diagonal, the rotor's
    reflected inertia included). Raises a ScenarioError naming the joint and the limit.
    reference: the scenario's TaskReference if one is at hand (its arm plant is then used)."""
    from ..common.arm import JOINT_NAMES
    from ..common.checks import ScenarioError
    from ..task.reference import TaskReference, initial_state

    reference = reference or TaskReference(scenario)
    plant = reference.kinematics.plant
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, initial_state(scenario, reference)[0])
    inertia = np.diag(plant.CalcMassMatrix(ctx))
    h = scenario.plant.time_step
    for j, (K_D, I) in enumerate(zip(scenario.controller.K_D, inertia)):
        limit = 2.0 * I / h
        if K_D >= limit:
            raise ScenarioError(
                f"controller.K_D[{j}] = {K_D:g} cannot be stable at plant.time_step = {h:g} s: joint "
                f"'{JOINT_NAMES[j]}' (inertia {I:.4f} kg m^2 at q(0), the rotor's included) needs "
                f"K_D < 2 I / h = {limit:.3g}; lower the gain or the step"
            )
