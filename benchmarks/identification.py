"""Identification on an arm the package did not write, end to end (docs/identification.md).

    python benchmarks/identification.py [--spread 0.3] [--noise 0.02] [--duration 21] [--out DIR]

The simulated arm is a copy of the URDF with its masses, centres of mass, inertias and rotor
inertias each changed by up to `spread` (robot.plant_urdf), its friction changed too, encoder
quantisation on and the measured torque noisy (hardware.torque_noise_std). Then: `excite` (two
periods, seed 0) to fit, another excitation (seed 1) and the paper task in contact (neural) held
out; `identify`; the base parameters against the truth; the truth's own score on the held-out
runs (the measurement's floor); and the adaptive compensator on the paper task started from half
the model (the default) and from the identified arm. Prints it all; writes identification.json.
"""

import argparse
import json
from pathlib import Path

VISCOUS = [0.8, 0.6, 0.75, 0.12, 0.13]
COULOMB = [0.3, 0.75, 0.5, 0.1, 0.06]


def main():
    from scorbot_drake import load_scenario, simulate
    from scorbot_drake.ident.base import arm_base_parameters
    from scorbot_drake.ident.estimate import prediction_errors, samples_of
    from scorbot_drake.ident.excite import run_excite
    from scorbot_drake.ident.identify import run_identify
    from scorbot_drake.ident.model import ArmRegressor, plant_parameters
    from scorbot_drake.ident.urdf import write_perturbed
    from scorbot_drake.model.world import make_arm_plant
    from scorbot_drake.station.friction import JointFrictionConfig

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--spread", type=float, default=0.3)
    p.add_argument("--noise", type=float, default=0.02)
    p.add_argument("--duration", type=float, default=21.0, help="the paper task's runs [s]")
    p.add_argument("--out", default="out/identification")
    p.add_argument("--json", default=str(Path(__file__).with_name("identification.json")))
    args = p.parse_args()
    root = Path(args.out)
    root.mkdir(parents=True, exist_ok=True)
    truth = write_perturbed(load_scenario("paper"), root / "truth.urdf", args.spread, seed=0)

    def arm(base="paper"):
        s = load_scenario(base)
        s.robot.plant_urdf = str(truth)
        s.joint_friction.viscous, s.joint_friction.coulomb = list(VISCOUS), list(COULOMB)
        s.hardware.torque_noise_std = args.noise
        return s

    fit = run_excite(arm(), root / "excite_fit", periods=2, seed=0)
    held = run_excite(arm(), root / "excite_held", periods=1, seed=1)
    task = simulate(arm(), "neural", out_dir=root / "paper_neural", duration=args.duration)
    m = run_identify([root / "excite_fit"], root / "identified",
                     validate=[root / "excite_held", root / "paper_neural"])
    model = load_scenario("paper")
    true_scenario = load_scenario("paper")
    true_scenario.robot.urdf = str(truth)
    theta_true = plant_parameters(make_arm_plant(true_scenario), JointFrictionConfig(viscous=VISCOUS, coulomb=COULOMB))
    base = arm_base_parameters(model)
    beta_true = base.of(theta_true)
    regressor = ArmRegressor(model)
    floor = {name: prediction_errors(regressor, samples_of(root / name, model), lambda W: W @ theta_true)
             for name in ("excite_held", "paper_neural")}
    rows = []
    for b, t in zip(m["base_parameters"], beta_true):
        well = abs(t) > 1e-6 and b["std"] < 0.01 * abs(t)  # well excited: a relative std below 1%
        rows.append({**b, "truth": float(t), "well_excited": bool(well),
                     "error_percent": float(100 * (b["least_squares"] - t) / abs(t)) if abs(t) > 1e-6 else None})
    adaptive = {}
    for start, initial in (("half the model", ""), ("identified", str(root / "identified" / "identified.urdf"))):
        s = arm()
        s.controller.adaptive.initial_urdf = initial
        r = simulate(s, "adaptive", out_dir=root / f"adaptive_{start.replace(' ', '_')}", duration=args.duration)
        adaptive[start] = {k: r.get(k) for k in ("status", "eps_s", "eps_lambda", "eps_s_after_landing",
                                                 "eps_lambda_after_landing")}
    result = {"spread": args.spread, "noise": args.noise, "excitation_condition": fit["excitation_condition"],
              "paper_task_condition": fit["paper_task_condition"], "held_out_condition": held["excitation_condition"],
              "task_status": task["status"], "solver": m["solver"], "solve_time": m["solve_time"],
              "torque_rms_error_percent": {Path(run).name: e for run, e in m["torque_rms_error_percent"].items()},
              "truth_floor_percent": floor,
              "base_parameters": rows, "adaptive_on_the_paper_task": adaptive}
    Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    print(f"condition: excitation {fit['excitation_condition']:.1f}, the paper task {fit['paper_task_condition']:.1f}")
    print(f"consistent estimate: {m['solver']} in {m['solve_time'] * 1e3:.1f} ms")
    for run, errors in m["torque_rms_error_percent"].items():
        print(f"{run}:")
        for k, e in errors.items():
            print(f"  {k:14s} " + " ".join(f"{x:6.2f}" for x in e))
        name = Path(run).name
        if name in floor:
            print(f"  {'the truth':14s} " + " ".join(f"{x:6.2f}" for x in floor[name]))
    well = [r for r in rows if r["well_excited"]]
    print(f"well excited (std < 1%): {len(well)}, largest error {max(abs(r['error_percent']) for r in well):.2f}%")
    for r in well:
        print(f"  {r['expression'][:70]:70s} {r['error_percent']:+6.2f}%")
    for start, r in adaptive.items():
        print(f"adaptive from {start}: {r['status']}, eps_s {r['eps_s']:.4f}, eps_lambda {r['eps_lambda']:.4f}")
    print(f"written {args.json}")


if __name__ == "__main__":
    main()
