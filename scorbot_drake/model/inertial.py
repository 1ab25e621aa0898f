"""The arm's inertial parameters as the adaptive controller and the identification number them
(SPEC section 5; docs/adaptive.md, docs/identification.md).

Parameters a (55), in this order (`parameter_names()`):

- 5 links x 10: turret, upper_arm, forearm, wrist_pitch_link, and the roll group. For each, in
  the body's own frame B and about its origin Bo: [m, m cx, m cy, m cz, Ixx, Iyy, Izz, Ixy,
  Ixz, Iyz] (c = p_BoBcm, I = I_BBo, the inertia tensor's entries, Ixy = -sum m x y): one
  SpatialInertia per link, without shifting.
- The roll group is the roll flange with the tool welded to it (the F/T sensor weld), lumped
  into the flange's frame: its parameters are M_flange + (M_tool shifted to the flange's origin
  and re-expressed in its frame), and a plant that carries the group on the flange carries a
  zero inertia on the tool.
- 5 viscous coefficients b (N m s/rad).

Beside them, known and not estimated: the reflected rotor inertia of each joint
(`reflected_inertia`, the URDF's actuators).
"""

from __future__ import annotations

import numpy as np
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import RotationalInertia, SpatialInertia, UnitInertia

from ..common.arm import FLANGE_BODY, NUM_JOINTS, TOOL_BODY

LINK_BODIES = ("turret", "upper_arm", "forearm", "wrist_pitch_link", FLANGE_BODY)
"""The moving links whose inertial parameters are estimated; the last carries the roll group."""
LINK_PARAMETERS = ("m", "mcx", "mcy", "mcz", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")
"""One link's 10 parameters, in its body frame, about its origin."""
N_PER_LINK = len(LINK_PARAMETERS)
NUM_LINK_PARAMETERS = N_PER_LINK * len(LINK_BODIES)  # 50
NUM_PARAMETERS = NUM_LINK_PARAMETERS + NUM_JOINTS  # 55
VISCOUS = slice(NUM_LINK_PARAMETERS, NUM_PARAMETERS)
"""Where the viscous coefficients b sit in a."""


def parameter_names() -> list[str]:
    """'turret.m', ..., 'roll_flange.Iyz', 'b1', ..., 'b5': the layout of a."""
    names = [f"{body}.{p}" for body in LINK_BODIES for p in LINK_PARAMETERS]
    return names + [f"b{j + 1}" for j in range(NUM_JOINTS)]



def parameters_of(M: SpatialInertia) -> np.ndarray:
    """[m, m c (3), Ixx, Iyy, Izz, Ixy, Ixz, Iyz] of a spatial inertia M_BBo_B."""
    I = M.CalcRotationalInertia().CopyToFullMatrix3()
    return np.array([M.get_mass(), *M.CalcComMoment(), I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])


def spatial_inertia_of(phi) -> SpatialInertia:
    """The SpatialInertia M_BBo_B of one link's 10 parameters (m > 0, or all zero)."""
    phi = np.asarray(phi, float)
    m = phi[0]
    if m == 0.0:
        if np.any(phi[1:]):
            raise ValueError(f"link parameters with m = 0 but a first or second moment: {phi}")
        return SpatialInertia.Zero()
    I = RotationalInertia(*phi[4:10])
    return SpatialInertia(m, phi[1:4] / m, UnitInertia().SetFromRotationalInertia(I, m), skip_validity_check=True)


def _roll_group(plant: MultibodyPlant, context) -> SpatialInertia:
    """The flange's and the welded tool's spatial inertias, summed about the flange origin Fo, in F."""
    flange, tool = plant.GetBodyByName(FLANGE_BODY), plant.GetBodyByName(TOOL_BODY)
    X_FT = plant.CalcRelativeTransform(context, flange.body_frame(), tool.body_frame())
    M_T_To_F = tool.CalcSpatialInertiaInBodyFrame(context).ReExpress(X_FT.rotation())
    M = flange.CalcSpatialInertiaInBodyFrame(context)
    M += M_T_To_F.Shift(-X_FT.translation())  # about Fo: p_ToFo_F = -p_FoTo_F
    return M


def link_parameters(plant: MultibodyPlant, context=None) -> np.ndarray:
    """The 50 link parameters held by a float plant (its defaults, or a context's)."""
    context = context or plant.CreateDefaultContext()
    out = []
    for name in LINK_BODIES:
        if name == FLANGE_BODY:
            M = _roll_group(plant, context)
        else:
            M = plant.GetBodyByName(name).CalcSpatialInertiaInBodyFrame(context)
        out.append(parameters_of(M))
    return np.concatenate(out)


def set_link_parameters(plant: MultibodyPlant, context, a_links) -> None:
    """Puts 50 link parameters into a float plant's context; the roll group goes on the flange,
    the tool gets a zero inertia (the inverse dynamics then sees the same group)."""
    a_links = np.asarray(a_links, float).reshape(len(LINK_BODIES), N_PER_LINK)
    for name, phi in zip(LINK_BODIES, a_links):
        plant.GetBodyByName(name).SetSpatialInertiaInBodyFrame(context, spatial_inertia_of(phi))
    plant.GetBodyByName(TOOL_BODY).SetSpatialInertiaInBodyFrame(context, SpatialInertia.Zero())


def reflected_inertia(plant: MultibodyPlant) -> np.ndarray:
    """M_r, the actuators' reflected rotor inertia at each joint, gear_ratio^2 rotor_inertia (5)."""
    out = np.zeros(plant.num_velocities())
    for i in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(i)
        out[actuator.joint().velocity_start()] = actuator.default_reflected_inertia()
    return out


__all__ = ["LINK_BODIES", "LINK_PARAMETERS", "NUM_LINK_PARAMETERS", "NUM_PARAMETERS", "N_PER_LINK", "VISCOUS", "link_parameters", "parameter_names", "parameters_of", "reflected_inertia", "set_link_parameters", "spatial_inertia_of"]
