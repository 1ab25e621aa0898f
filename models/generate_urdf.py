"""Writes models/scorbot.urdf from the SCORBOT-ER 4pc facts of SPEC section 1.

Run `python models/generate_urdf.py` after changing a number here; a test checks that the
committed URDF is what this script writes.

Kinematics. Standard Denavit-Hartenberg parameters (vendor controller parameter files):

    i  theta      d      a      alpha
    1  q1         0.349  0.016  +pi/2
    2  q2         0      0.221  0
    3  q3         0      0.221  0
    4  q4 + pi/2  0      0      +pi/2
    5  q5         0.145  0      0

A DH step is Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i); a URDF joint applies its fixed origin
first and its rotation last. So the frame of link i is DH frame i-1 turned by q_i about its z
axis, and the origin of joint i+1 in link i is the fixed part Tz(d_i) Tx(a_i) Rx(alpha_i)
(the pi/2 offset of joint 4 folded in as an extra Rz). The URDF's joint angles are then the
SPEC's q, and q = 0 is the DH zero pose. Point D (frame `tool_tip`) is DH frame 5.

Inertia. No public source gives measured link masses or inertias; SPEC section 1 gives estimates.
Each link is a solid box or cylinder of its rough real outline (dimensions below, in m), with its
centre of mass on the link's axis mid-way along it, and its inertia is that solid's about the
centre of mass: box m/12 (b^2 + c^2), cylinder m/12 (3 r^2 + h^2) across and m r^2 / 2 along.

Force/torque sensor. The tool (a pad holder ending in a 20 x 20 mm flat pad, SPEC section 2) is
welded to the roll flange by the joint `ft_sensor_weld`; its reaction wrench is the measurement.
Only the tool (0.05 kg) lies beyond it; the rest of the roll group (0.45 kg) lies above it.
"""

from __future__ import annotations

import math
from pathlib import Path

HERE = Path(__file__).resolve().parent

JOINT_NAMES = ["base", "shoulder", "elbow", "wrist_pitch", "wrist_roll"]
# Manual's ranges in degrees (lower, upper).
RANGES_DEG = [(-155, 155), (-35, 130), (-130, 130), (-130, 130), (-570, 570)]
SPEEDS_DEG_S = [20, 26, 26, 83, 106]  # datasheet joint speeds
GEAR_RATIOS = [638, 511, 511, 126, 126]
MOTOR_STALL_TORQUE = 0.106  # N m, peak
ROTOR_INERTIA = 2e-6  # kg m^2 on the motor side

TOOL_MASS = 0.05
SENSOR_Z = 0.125  # sensor (weld) position along the roll axis, from the wrist centre, m
D5 = 0.145  # DH d5: wrist centre to point D
PAD_THICKNESS = 0.003


def box(m, sx, sy, sz):
    return (m / 12 * (sy**2 + sz**2), m / 12 * (sx**2 + sz**2), m / 12 * (sx**2 + sy**2))


def cylinder(m, r, h, axis):
    across = m / 12 * (3 * r**2 + h**2)
    along = m * r**2 / 2
    return tuple(along if k == axis else across for k in "xyz")


# name: (mass, com in the link frame, principal inertias, visual shape, outline comment)
LINKS = {
    "base_link": (4.3, (0, 0, 0.05), cylinder(4.3, 0.11, 0.10, "z"),
                  '<cylinder radius="0.11" length="0.10"/>', "fixed base: cylinder r 0.11, h 0.10"),
    "turret": (2.6, (0, 0, 0.2245), cylinder(2.6, 0.07, 0.249, "z"),
               '<cylinder radius="0.07" length="0.249"/>', "link 1: column r 0.07 from z 0.10 to 0.349"),
    "upper_arm": (1.6, (0.1105, 0, 0), box(1.6, 0.221, 0.06, 0.09),
                  '<box size="0.221 0.06 0.09"/>', "link 2: box 0.221 x 0.06 x 0.09"),
    "forearm": (1.3, (0.1105, 0, 0), box(1.3, 0.221, 0.05, 0.07),
                '<box size="0.221 0.05 0.07"/>', "link 3: box 0.221 x 0.05 x 0.07"),
    "wrist_pitch_link": (0.5, (0, -0.03, 0), cylinder(0.5, 0.03, 0.06, "y"),
                         '<cylinder radius="0.03" length="0.06"/>',
                         "link 4: cylinder r 0.03, 0.06 long on the roll axis (-y here)"),
    "roll_flange": (0.5 - TOOL_MASS, (0, 0, 0.0925), cylinder(0.5 - TOOL_MASS, 0.03, 0.065, "z"),
                    '<cylinder radius="0.03" length="0.065"/>',
                    "link 5 above the sensor: cylinder r 0.03 from z 0.06 to 0.125"),
    "tool": (TOOL_MASS, (0, 0, 0.01), cylinder(TOOL_MASS, 0.01, 0.02, "z"),
             '<cylinder radius="0.01" length="0.02"/>', "pad holder beyond the sensor: cylinder r 0.01, h 0.02"),
}

# Visual origins (xyz, rpy) of each link's shape: centred on its centre of mass.
VISUAL_RPY = {"wrist_pitch_link": "1.5707963267948966 0 0"}

# (name, parent, child, xyz, rpy) of joint i's origin in link i-1: Tz(d) Tx(a) Rx(alpha) of
# DH row i-1, joint 4 with its +pi/2 offset.
HALF_PI = math.pi / 2
JOINTS = [
    ("base", "base_link", "turret", (0, 0, 0), (0, 0, 0)),
    ("shoulder", "turret", "upper_arm", (0.016, 0, 0.349), (HALF_PI, 0, 0)),
    ("elbow", "upper_arm", "forearm", (0.221, 0, 0), (0, 0, 0)),
    ("wrist_pitch", "forearm", "wrist_pitch_link", (0.221, 0, 0), (0, 0, HALF_PI)),
    ("wrist_roll", "wrist_pitch_link", "roll_flange", (0, 0, 0), (HALF_PI, 0, 0)),
]


def fmt(v):
    return " ".join(repr(float(x)) if x != 0 else "0" for x in v)


def link_xml(name):
    m, com, (ixx, iyy, izz), shape, comment = LINKS[name]
    rpy = VISUAL_RPY.get(name, "0 0 0")
    extra = ""
    if name == "tool":
        extra = f"""
    <!-- The tip: a 20 x 20 mm flat pad whose side walls are undercut (20 x 20 mm bottom,
         14 x 14 mm top, 3 mm high), rigid hydroelastic. Its bottom face holds point D.
         Proximity properties here are the defaults; the world replaces them from the scenario. -->
    <visual name="tip_pad_visual">
      <origin xyz="0 0 {SENSOR_Z_TO_TIP - PAD_THICKNESS / 2!r}"/>
      <geometry><box size="0.02 0.02 {PAD_THICKNESS}"/></geometry>
    </visual>
    <collision name="tip_pad">
      <origin xyz="0 0 {SENSOR_Z_TO_TIP!r}" rpy="3.141592653589793 0 0"/>
      <geometry><mesh filename="tip_pad.obj"/></geometry>
      <drake:proximity_properties>
        <drake:rigid_hydroelastic/>
        <drake:mu_dynamic value="0.2"/>
        <drake:mu_static value="0.2"/>
        <drake:hunt_crossley_dissipation value="10.0"/>
      </drake:proximity_properties>
    </collision>"""
    return f"""  <!-- {comment}; {m} kg -->
  <link name="{name}">
    <inertial>
      <origin xyz="{fmt(com)}"/>
      <mass value="{m!r}"/>
      <inertia ixx="{ixx!r}" ixy="0" ixz="0" iyy="{iyy!r}" iyz="0" izz="{izz!r}"/>
    </inertial>
    <visual>
      <origin xyz="{fmt(com)}" rpy="{rpy}"/>
      <geometry>{shape}</geometry>
    </visual>{extra}
  </link>
"""


SENSOR_Z_TO_TIP = D5 - SENSOR_Z  # tool frame (at the sensor) to point D along the roll axis


def joint_xml(i, name, parent, child, xyz, rpy):
    lo, hi = (math.radians(a) for a in RANGES_DEG[i])
    effort = MOTOR_STALL_TORQUE * GEAR_RATIOS[i]
    speed = math.radians(SPEEDS_DEG_S[i])
    return f"""  <joint name="{name}" type="revolute">
    <parent link="{parent}"/>
    <child link="{child}"/>
    <origin xyz="{fmt(xyz)}" rpy="{fmt(rpy)}"/>
    <axis xyz="0 0 1"/>
    <limit lower="{lo!r}" upper="{hi!r}" effort="{effort!r}" velocity="{speed!r}"/>
  </joint>
  <transmission name="{name}_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="{name}"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="{name}_motor">
      <drake:rotor_inertia value="{ROTOR_INERTIA!r}"/>
      <drake:gear_ratio value="{float(GEAR_RATIOS[i])!r}"/>
    </actuator>
  </transmission>
"""


def pad_obj() -> str:
    """12-triangle frustum: 20 x 20 mm bottom face at z = 0, 14 x 14 mm top at z = +3 mm.

    In the mesh's own frame z points into the pad; the URDF flips it so that the bottom face
    lies at point D facing out of the tool. Side walls lean 63 deg above horizontal (undercut).
    """
    b, t, h = 0.010, 0.007, PAD_THICKNESS
    v = [(-b, -b, 0), (b, -b, 0), (b, b, 0), (-b, b, 0), (-t, -t, h), (t, -t, h), (t, t, h), (-t, t, h)]
    # Outward normals (counter-clockwise seen from outside).
    f = [(1, 3, 2), (1, 4, 3),  # bottom (z = 0), normal -z
         (5, 6, 7), (5, 7, 8),  # top, normal +z
         (1, 2, 6), (1, 6, 5), (2, 3, 7), (2, 7, 6), (3, 4, 8), (3, 8, 7), (4, 1, 5), (4, 5, 8)]
    lines = ["# tip pad: undercut frustum, written by models/generate_urdf.py"]
    lines += [f"v {x!r} {y!r} {z!r}" for x, y, z in v]
    lines += [f"f {a} {b_} {c}" for a, b_, c in f]
    return "\n".join(lines) + "\n"


def urdf() -> str:
    parts = ['<?xml version="1.0"?>\n<!-- SCORBOT-ER 4pc, written by models/generate_urdf.py; edit that, not this. -->\n'
             '<robot name="scorbot" xmlns:drake="http://drake.mit.edu">\n']
    parts.append(link_xml("base_link"))
    for i, (name, parent, child, xyz, rpy) in enumerate(JOINTS):
        parts.append(link_xml(child))
        parts.append(joint_xml(i, name, parent, child, xyz, rpy))
    parts.append(link_xml("tool"))
    parts.append(f"""  <!-- The force/torque sensor: its reaction wrench is the measured wrench. -->
  <joint name="ft_sensor_weld" type="fixed">
    <parent link="roll_flange"/>
    <child link="tool"/>
    <origin xyz="0 0 {SENSOR_Z!r}"/>
  </joint>
  <!-- Point D, the tool tip: DH frame 5 (z out of the tool). -->
  <frame name="tool_tip" link="tool" xyz="0 0 {SENSOR_Z_TO_TIP!r}" rpy="0 0 0"/>
</robot>
""")
    return "".join(parts)


def main():
    (HERE / "scorbot.urdf").write_text(urdf())
    (HERE / "tip_pad.obj").write_text(pad_obj())


if __name__ == "__main__":
    main()
