"""A task of one's own on a curved surface, set up from Python: a circle over the top of a ball
lying on the table, traced by a ball tip with the tool held straight down, at a force that
steps from 8 to 12 N; then its figures of merit and the drawing of the tip's path on the ball.

    python examples/surface_task.py [--duration SECONDS] [--out DIR]

The same task as a file is `scenarios/ball.yaml` with
`task: {path: !Circle {center: [0, 0], radius: 0.03}, force_profile: !Steps {levels: [8, 12],
times: [0, 5]}}`; docs/scenario.md lists every key.
"""

import argparse

import scorbot_drake
from scorbot_drake.runs.run_folder import load_run
from scorbot_drake.task.force_profiles import Steps
from scorbot_drake.task.paths import Circle
from scorbot_drake.views.plots import plot_path


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=None, help="shorten the run (default: the whole task)")
    p.add_argument("--out", default="out/example_surface_task")
    args = p.parse_args()

    scenario = scorbot_drake.load_scenario("ball")  # the ball on the table, a ball tip, stiff gains
    task = scenario.task
    task.path = Circle(center=[0.0, 0.0], radius=0.03)  # (u, v) seen from above
    task.lap_period, task.laps = 10.0, 1.0
    task.force_profile = Steps(levels=[8.0, 12.0], times=[0.0, 5.0])
    scenario.name = "ball_circle"

    metrics = scorbot_drake.simulate(scenario, controller="neural", out_dir=args.out, duration=args.duration)
    print(f"{scenario.name}: eps_s = {metrics['eps_s']:.4f} rad/s, eps_lambda = {metrics['eps_lambda']:.4f} N, "
          f"tip error RMS after the ramps {1e3 * metrics['tip_error_rms_after_ramps']:.2f} mm, "
          f"T/lambda sliding {metrics['mean_T_over_lambda_sliding']:.3f}, status {metrics['status']}")
    print("wrote", plot_path(scenario, load_run(args.out), f"{args.out}/fig7_path.png"))


if __name__ == "__main__":
    main()
