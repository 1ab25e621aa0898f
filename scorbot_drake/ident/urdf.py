"""URDFs of the arm with other inertial parameters: the identified arm (`write_identified`), and
an arm that differs from the package's model by a given spread (`write_perturbed`), to stand for
a real arm in tests and studies.

Both copy the package's URDF and change only the <inertial> elements of the moving links and the
transmissions' drake:rotor_inertia, writing the meshes' paths absolute, so that the file loads in
Drake's plain Parser wherever it lies. The identified roll group (the flange with the tool) goes
on the flange, less the tool's own inertial, which stays the URDF's: the F/T sensor is tared for
the tool, as a real one is.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ..common.arm import FLANGE_BODY, JOINT_NAMES, NUM_JOINTS, TOOL_BODY
from ..common.resources import resolve
from ..model.inertial import (
    LINK_BODIES,
    N_PER_LINK,
    link_parameters,
    parameters_of,
    reflected_inertia,
)
from ..model.world import make_arm_plant
from .model import ROTOR

ET.register_namespace("drake", "http://drake.mit.edu")  # Drake's parser reads the drake: prefix by name


def _inertial_of(phi) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, centre of mass, inertia about it) of one link's 10 parameters (about its origin)."""
    m, h = float(phi[0]), np.asarray(phi[1:4], float)
    Ixx, Iyy, Izz, Ixy, Ixz, Iyz = phi[4:10]
    I_o = np.array([[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]], float)
    c = h / m if m > 0 else np.zeros(3)
    return m, c, I_o - m * (np.dot(c, c) * np.eye(3) - np.outer(c, c))


def _set_inertial(link: ET.Element, phi) -> None:
    m, c, I = _inertial_of(phi)
    if not m > 0:
        raise ValueError(f"link {link.get('name')}: identified mass {m:.3g} kg, allowed > 0 (a link the runs do not "
                         "load: a prior with its mass, a larger pull, or more motion)")
    inertial = link.find("inertial")
    if inertial is None:
        inertial = ET.SubElement(link, "inertial")
    for child in list(inertial):
        inertial.remove(child)
    ET.SubElement(inertial, "origin", xyz=" ".join(f"{x:.9g}" for x in c), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=f"{m:.9g}")
    ET.SubElement(inertial, "inertia", ixx=f"{I[0, 0]:.9g}", iyy=f"{I[1, 1]:.9g}", izz=f"{I[2, 2]:.9g}",
                  ixy=f"{I[0, 1]:.9g}", ixz=f"{I[0, 2]:.9g}", iyz=f"{I[1, 2]:.9g}")


def tool_about_flange(scenario) -> np.ndarray:
    """The tool's 10 parameters about the flange's origin, in its frame (the roll group's share)."""
    plant = make_arm_plant(scenario)
    context = plant.CreateDefaultContext()
    flange, tool = plant.GetBodyByName(FLANGE_BODY), plant.GetBodyByName(TOOL_BODY)
    X_FT = plant.CalcRelativeTransform(context, flange.body_frame(), tool.body_frame())
    M = tool.CalcSpatialInertiaInBodyFrame(context).ReExpress(X_FT.rotation()).Shift(-X_FT.translation())
    return parameters_of(M)


def _write(scenario, dst, links: dict, rotor_inertia) -> Path:
    """The package's URDF (robot.urdf) with links' parameters (name -> 10, about the origin) and
    the joints' reflected rotor inertia (5), written to dst."""
    src = resolve(scenario.robot.urdf)
    tree = ET.parse(src)
    root = tree.getroot()
    for link in root.iter("link"):
        if link.get("name") in links:
            _set_inertial(link, links[link.get("name")])
    plant = make_arm_plant(scenario)
    written = set()
    for transmission in root.iter("transmission"):
        joint = transmission.find("joint").get("name")
        if joint not in JOINT_NAMES:
            continue
        j = JOINT_NAMES.index(joint)
        actuator_element = transmission.find("actuator")
        actuator = plant.GetJointActuatorByName(actuator_element.get("name"))
        value = f"{max(0.0, rotor_inertia[j]) / actuator.default_gear_ratio() ** 2:.9g}"
        found = [el for el in transmission.iter() if el.tag.endswith("rotor_inertia")]
        for el in found:
            el.set("value", value)
        if not found:  # a URDF without it: the identified rotor inertia must not be lost
            ET.SubElement(actuator_element, "{http://drake.mit.edu}rotor_inertia", value=value)
        written.add(joint)
    missing = [name for name in JOINT_NAMES if name not in written]
    if missing:
        raise ValueError(f"robot.urdf '{src}': no transmission for joint(s) {', '.join(missing)}, where the "
                         "identified rotor inertia goes (drake:rotor_inertia)")
    for mesh in root.iter("mesh"):
        name = mesh.get("filename")
        if name and "://" not in name and not Path(name).is_absolute():
            mesh.set("filename", str((src.parent / name).resolve()))
    dst = Path(dst)
    tree.write(dst, xml_declaration=True, encoding="utf-8")
    return dst


def write_identified(scenario, theta, dst) -> Path:
    """identified.urdf of theta (65): the links' inertials and the rotor inertias."""
    theta = np.asarray(theta, float)
    links = {name: theta[N_PER_LINK * i: N_PER_LINK * (i + 1)] for i, name in enumerate(LINK_BODIES)}
    links[FLANGE_BODY] = links[FLANGE_BODY] - tool_about_flange(scenario)
    return _write(scenario, dst, links, theta[ROTOR])


def write_perturbed(scenario, dst, spread: float = 0.3, seed: int = 0) -> Path:
    """A URDF whose moving links' masses, centres of mass and inertias (about the centre) and whose
    rotor inertias each differ from the model's by a factor drawn in [1 - spread, 1 + spread]
    (the inertias' diagonals kept a valid triangle)."""
    rng = np.random.default_rng(seed)
    plant = make_arm_plant(scenario)
    a = link_parameters(plant)
    links = {}
    for i, name in enumerate(LINK_BODIES):
        phi = a[N_PER_LINK * i: N_PER_LINK * (i + 1)]
        if name == FLANGE_BODY:
            phi = phi - tool_about_flange(scenario)
        m, c, I = _inertial_of(phi)
        while True:
            d = np.diag(I) * rng.uniform(1 - spread, 1 + spread, 3)
            if d[0] + d[1] >= d[2] and d[1] + d[2] >= d[0] and d[0] + d[2] >= d[1]:
                break
        m2, c2 = m * rng.uniform(1 - spread, 1 + spread), c * rng.uniform(1 - spread, 1 + spread, 3)
        I2 = np.diag(d)
        I_o = I2 + m2 * (np.dot(c2, c2) * np.eye(3) - np.outer(c2, c2))
        links[name] = np.array([m2, *(m2 * c2), I_o[0, 0], I_o[1, 1], I_o[2, 2], I_o[0, 1], I_o[0, 2], I_o[1, 2]])
    rotor = reflected_inertia(plant) * rng.uniform(1 - spread, 1 + spread, NUM_JOINTS)
    return _write(scenario, dst, links, rotor)


__all__ = ["tool_about_flange", "write_identified", "write_perturbed"]
