"""A controller of one's own as a plain Drake LeafSystem that presses the tool along the surface
normal, using only what a controller factory is given (docs/extending.md).

The factory make(scenario, kinematics) receives the scenario and the constraint's kinematics (a
`ConstraintKinematics`); `kinematics.evaluate(q)` gives, at the arm's q, J_h (dh/dq, the
direction in joint space that presses along the normal) and L (qdot = L theta1dot, the motions
that keep the tool on the surface). The law: gravity from the controller's own arm model, a PD on
the reduced coordinates theta1 = (q1, q3, q4, q5) mapped through L, and the force pushed along
J_h^T:

    u = G(q) + K_D L s - J_h^T (lambda_d + K_F (lambda_d - lambda)),   s = edot + Lambda e.

    python examples/pressing_controller.py [--duration SECONDS]
    scorbot-drake simulate --scenario paper --controller examples/pressing_controller.py:make
"""

import argparse

from pydrake.systems.framework import LeafSystem

import scorbot_drake
from scorbot_drake.common.arm import NUM_JOINTS, THETA1_INDEX
from scorbot_drake.common.ports import READING, REFERENCE
from scorbot_drake.model.kinematics import ConstraintKinematics


class PressingController(LeafSystem):
    """The three documented inputs in, the joint torques out (docs/extending.md's contract)."""

    def __init__(self, kinematics, K_D=10.0, Lambda=10.0, K_F=1.0):
        super().__init__()
        self.kinematics, self.K_D, self.Lambda, self.K_F = kinematics, K_D, Lambda, K_F
        self.plant = kinematics.plant  # the controller's own arm model
        self.plant_context = self.plant.CreateDefaultContext()
        self.state = self.DeclareVectorInputPort("plant_state", 2 * NUM_JOINTS)
        self.reading = self.DeclareVectorInputPort("sensor_reading", READING.size)
        self.reference = self.DeclareVectorInputPort("reference", REFERENCE.size)
        self.DeclareVectorOutputPort("actuation", NUM_JOINTS, self.CalcActuation,
                                     prerequisites_of_calc={self.state.ticket(), self.reading.ticket(),
                                                            self.reference.ticket()})

    def CalcActuation(self, context, output):
        x = self.state.Eval(context)
        q, qdot = x[:NUM_JOINTS], x[NUM_JOINTS:]
        reading = READING.split(self.reading.Eval(context))
        ref = REFERENCE.split(self.reference.Eval(context))
        at_q = self.kinematics.evaluate(q)  # J_h (1 x 5), L (5 x 4), ... at this q
        e = ref["theta1d"] - q[THETA1_INDEX]
        s = (ref["theta1d_dot"] - qdot[THETA1_INDEX]) + self.Lambda * e
        lambda_d = ref["lambda_d"][0]
        lambda_err = lambda_d - reading["lambda"][0]
        self.plant.SetPositions(self.plant_context, q)
        gravity = -self.plant.CalcGravityGeneralizedForces(self.plant_context)
        output.SetFromVector(gravity + self.K_D * (at_q.L @ s) - at_q.J_h.ravel() * (lambda_d + self.K_F * lambda_err))


def make(scenario, kinematics):
    """The controller factory: what `--controller FILE.py:make` calls."""
    return PressingController(kinematics)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--duration", type=float, default=None)
    args = p.parse_args()
    scenario = scorbot_drake.load_scenario("paper")
    controller = make(scenario, ConstraintKinematics.from_scenario(scenario))  # as the station's builder calls it
    m = scorbot_drake.simulate(scenario, controller=controller, duration=args.duration)
    after = m.get("mean_lambda_err_after_ramp")  # absent from a run shorter than the force ramp
    print(f"pressing controller: eps_s = {m['eps_s']:.4f} rad/s, eps_lambda = {m['eps_lambda']:.4f} N, "
          f"mean lambda_err after the ramp {'-' if after is None else f'{after:+.3f} N'} ({m['status']})")


if __name__ == "__main__":
    main()
