"""A diagram with a controller of one's own.

The hybrid law (P-17) is one LeafSystem around a *compensator* that supplies f_hat. Here the
compensator is a plain model-based one written in a few lines: gravity from the controller's own
Drake plant, f_hat = G(q), no adaptation. It is wired into the same diagram as the paper's
controller (plant, hydroelastic table, joint friction, F/T sensor, reference) and run.

    python examples/own_controller.py [--duration SECONDS]
"""

import argparse

import numpy as np

import scorbot_drake
from scorbot_drake.control import Compensator, HybridForceController, effort_limits
from scorbot_drake.model.kinematics import ConstraintKinematics


class GravityCompensator(Compensator):
    """f_hat = G(q): the gravity torques of the arm model, known exactly; nothing is learned."""

    num_states = 0

    def __init__(self, kinematics):
        self.plant = kinematics.plant
        self.context = self.plant.CreateDefaultContext()

    def evaluate(self, state, sig, kinematics):
        self.plant.SetPositions(self.context, sig.q)
        G = -self.plant.CalcGravityGeneralizedForces(self.context)
        return G, np.zeros(0)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=None)
    args = p.parse_args()

    scenario = scorbot_drake.load_scenario("paper")
    kinematics = ConstraintKinematics.from_scenario(scenario)
    controller = HybridForceController(kinematics, scenario.controller, GravityCompensator(kinematics),
                                       effort_limits(kinematics.plant))
    metrics = scorbot_drake.simulate(scenario, controller=controller, duration=args.duration)
    after = metrics.get("mean_lambda_err_after_ramp")  # absent from a run shorter than the ramp (figures_absent)
    print(f"gravity model, paper gains: eps_s = {metrics['eps_s']:.4f} rad/s, eps_lambda = {metrics['eps_lambda']:.4f} N, "
          f"mean lambda_err after the ramp {'-' if after is None else f'{after:+.3f} N'} ({metrics['status']})")


if __name__ == "__main__":
    main()
