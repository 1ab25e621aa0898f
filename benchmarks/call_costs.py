"""What the controller's library calls cost, one at a time, outside the loop (warm caches).

    python benchmarks/call_costs.py [--n 2000]

Microseconds per call, the best of 5 passes: the constraint kinematics (each call at a new q
near the paper's task, so that Ldot and Omega include a fresh evaluate) and the adaptive
compensator's regressor (compiled, and by Drake's AutoDiff) and its two halves. Inside the closed
loop the same calls cost more (benchmarks/loop_breakdown.py times them there).
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np


def per_call(fn, n: int, repeats: int = 5) -> float:
    best = math.inf
    for _ in range(repeats):  # the best of several passes, against a busy machine
        t0 = time.perf_counter()
        for i in range(n):
            fn(i)
        best = min(best, time.perf_counter() - t0)
    return best / n * 1e6


def kinematics_costs(scenario, n: int) -> dict[str, float]:
    from scorbot_drake.model.constraint_eval import theta1_of
    from scorbot_drake.model.kinematics import ConstraintKinematics

    kin = ConstraintKinematics.from_scenario(scenario)
    q0 = kin.tool_down_ik(0.4, 0.0, 0.0)
    rng = np.random.default_rng(0)
    qs = q0 + 1e-3 * rng.standard_normal((n, 5))
    t1d = 0.1 * rng.standard_normal(4)
    out = {"evaluate": per_call(lambda i: kin.evaluate(qs[i]), n)}
    kin.evaluate(q0)
    out["evaluate_cached"] = per_call(lambda i: kin.evaluate(q0), n)
    out["Ldot"] = per_call(lambda i: kin.Ldot(qs[i], t1d), n)
    out["Ldot_times"] = per_call(lambda i: kin.Ldot_times(qs[i], t1d, t1d), n)
    kin.omega(theta1_of(q0), q0[1])
    out["omega"] = per_call(lambda i: kin.omega(theta1_of(qs[i])), n)
    out["tool_down_ik"] = per_call(lambda i: kin.tool_down_ik(0.35 + qs[i][0], qs[i][0], qs[i][4]), n)
    return out


def adaptive_costs(scenario, n: int) -> dict[str, float]:
    from scorbot_drake.common.ports import READING, REFERENCE
    from scorbot_drake.control import ControlSignals
    from scorbot_drake.control.adaptive import AdaptiveCompensator, Regressor
    from scorbot_drake.control.law_kernel import THETA1
    from scorbot_drake.model.kinematics import ConstraintKinematics

    kin = ConstraintKinematics.from_scenario(scenario)
    reg = Regressor(kin.plant)
    comp = AdaptiveCompensator(reg, scenario.controller.adaptive, scenario.joint_friction.viscous)
    q0 = kin.tool_down_ik(0.4, 0.0, 0.0)
    rng = np.random.default_rng(0)
    qs = q0 + 1e-3 * rng.standard_normal((n, 5))
    vs = 0.1 * rng.standard_normal((n, 5))
    state = comp.initial_state()
    reading = READING.pack(**{"lambda": 10.0, "F_E": np.zeros(6), "wrench_D_W": np.zeros(6)})

    def sig_at(q, v):
        # s = 0.01 on every theta1 joint (theta1d = theta1, theta1d_dot = theta1dot + 0.01).
        reference = REFERENCE.pack(theta1d=q[THETA1], theta1d_dot=v[THETA1] + 0.01, theta1d_ddot=v[THETA1],
                                   lambda_d=10.0, q_d=q, qdot_d=v, qddot_d=v)
        return ControlSignals.compute(0.0, np.concatenate([q, v]), reading, reference, kin.evaluate(q), np.ones(4),
                                      np.ones(5), 1.0)

    sigs = [sig_at(q, v) for q, v in zip(qs, vs)]
    out = {"Y_new_q": per_call(lambda i: reg.compute(qs[i], vs[i], vs[i], vs[i]), n)}
    out["Y_autodiff"] = per_call(lambda i: reg.links_autodiff(qs[i], vs[i], vs[i], vs[i]), min(n, 200))
    out["Y_same_q"] = per_call(lambda i: reg.compute(q0, vs[i], vs[i], vs[i]), n)
    out["features"] = per_call(lambda i: comp.features(sigs[i], kin), n)
    sigs[0].features = comp.features(sigs[0], kin)
    out["evaluate_given_features"] = per_call(lambda i: comp.evaluate(state, sigs[0], kin), n)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", type=int, default=2000)
    args = p.parse_args(argv)
    from scorbot_drake import load_scenario

    scenario = load_scenario("paper")
    for group, costs in (("kinematics", kinematics_costs(scenario, args.n)), ("adaptive", adaptive_costs(scenario, args.n))):
        for name, us in costs.items():
            print(f"{group:10s} {name:24s} {us:8.1f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
