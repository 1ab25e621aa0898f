"""The arm's names and sizes: the joints, the reduced coordinates and the model's frames.

Constants only, imported by every layer (nothing here imports the package)."""

NUM_JOINTS = 5
JOINT_NAMES = ["base", "shoulder", "elbow", "wrist_pitch", "wrist_roll"]
THETA1_INDEX = [0, 2, 3, 4]
"""theta1 = (q1, q3, q4, q5), the independent joints (SPEC section 3); q2 = Omega(theta1)."""
N1 = len(THETA1_INDEX)

MODEL_NAME = "scorbot"
BASE_BODY = "base_link"
TOOL_BODY = "tool"
FLANGE_BODY = "roll_flange"
TOOL_TIP_FRAME = "tool_tip"
BALL_CENTER_FRAME = "tool_ball_center"
SURFACE_GEOMETRY = "task_surface"
SENSOR_JOINT = "ft_sensor_weld"
TIP_GEOMETRY = "tip_pad"
TABLE_GEOMETRY = "table"
