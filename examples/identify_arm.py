"""Identify an arm the package did not write, then use the model: a copy of the URDF with its
masses, centres of mass and inertias off by up to 30% stands for a real arm (robot.plant_urdf),
its friction changed and its torque measured with noise. An excitation to fit, another held out,
`identify`, and the adaptive compensator started from the identified arm.

    python examples/identify_arm.py [--duration SECONDS] [--task-duration SECONDS] [--out DIR]
"""

import argparse
from pathlib import Path

import scorbot_drake
from scorbot_drake.ident.excite import run_excite
from scorbot_drake.ident.identify import run_identify
from scorbot_drake.ident.urdf import write_perturbed


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=20.0, help="the fitted excitation [s]")
    p.add_argument("--task-duration", type=float, default=None, help="the adaptive run (default: the whole task)")
    p.add_argument("--out", default="out/example_identify")
    args = p.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    truth = write_perturbed(scorbot_drake.load_scenario("paper"), out / "my_arm.urdf", spread=0.3, seed=0)

    def my_arm():
        s = scorbot_drake.load_scenario("paper")
        s.robot.plant_urdf = str(truth)  # the simulated arm; the controllers keep robot.urdf
        s.joint_friction.viscous = [0.8, 0.6, 0.75, 0.12, 0.13]
        s.hardware.torque_noise_std = 0.02
        return s

    fit = run_excite(my_arm(), out / "fit", duration=args.duration, seed=0)
    run_excite(my_arm(), out / "held", duration=max(4.0, args.duration / 2), seed=1)
    print(f"excitation: condition number {fit['excitation_condition']:.1f} (the paper's circle: "
          f"{fit['paper_task_condition']:.1f})")
    m = run_identify([out / "fit"], out / "identified", validate=[out / "held"])
    errors = m["torque_rms_error_percent"][str(out / "held")]
    for model in ("consistent", "prior"):
        print(f"held out, {model:10s}: torque RMS error per joint " + " ".join(f"{e:5.2f}%" for e in errors[model]))
    s = my_arm()
    s.controller.adaptive.initial_urdf = str(out / "identified" / "identified.urdf")
    r = scorbot_drake.simulate(s, controller="adaptive", duration=args.task_duration)
    print(f"adaptive from the identified arm: eps_s = {r['eps_s']:.4f} rad/s, eps_lambda = {r['eps_lambda']:.4f} N")


if __name__ == "__main__":
    main()
