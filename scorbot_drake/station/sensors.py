"""The force/torque sensor at the weld between the roll flange and the tool (SPEC section 2).

The plant's reaction-forces output gives, for the weld joint, the spatial force F_CJc_Jc that the
flange applies on the tool C at the joint's child frame Jc (here the tool frame T), expressed in
Jc. The tool's balance of forces, with its small inertia neglected, gives the wrench of the
environment on the tool:

    F_env = -(F_reaction + F_gravity)        (both at T)

i.e. the reading tared for the tool's own weight, as a real sensor is. Shifted to point D (the
tool tip) it yields the measured signals of the controllers:

    lambda = f_env . n                       normal force, > 0 when the tool presses on the
                                             surface; n = grad phi(p_D), the task surface's
                                             outward normal at D (z_W on the table)
    F_E    = [tau_D; f_env - lambda n]       the rest of the wrench at D (moments; friction
                                             force), expressed in the tool-tip frame D.

D is the frame `world.tip_frame_name` names: the pad's face centre, or a ball tip's centre.

F_E uses Drake's spatial order, moment first, to match the rows of the spatial Jacobian J_b.
`ForceTorqueSensor` is the ideal sensor. What a real one adds is a `SensorConditioning` after it
(`add_force_torque_sensor` puts it there when the scenario asks for it): Gaussian noise and a
first-order low-pass on the tared wrench at D in the tool-tip frame, sampled at the plant step,
neither adding a step of delay; and a dropout (SensorConfig.dropout_*) that makes the sensor read
NaN, or freeze at its last reading, for a window of time: a fault for the controller to ride
through. All are off by default.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.math import SpatialForce
from pydrake.systems.framework import BasicVector, LeafSystem

from ..common.arm import JOINT_NAMES, SENSOR_JOINT, TOOL_TIP_FRAME
from ..common.checks import config, nonneg, require
from ..common.layout import Layout
from ..common.ports import READING
from ..model.screw import ScrewChain, pose
from ..model.surfaces.plane import PlaneSurface


@config
class SensorConfig:
    """The force/torque sensor at the weld between roll flange and tool (SPEC section 2)."""

    force_noise_std: float = 0.0
    """Gaussian noise on each force component [N]; 0 is off."""
    torque_noise_std: float = 0.0
    """Gaussian noise on each moment component [N m]; 0 is off."""
    cutoff_frequency: float = 0.0
    """First-order low-pass cut-off [Hz]; 0 is off."""
    seed: int = 0
    dropout_start: float = 0.0
    """A sensor fault (issue of robustness): from this time [s] ..."""
    dropout_duration: float = 0.0
    """... for this long [s] (0: no fault) the sensor ..."""
    dropout_mode: str = "nan"
    """... reads NaN ("nan", as a driver that lost the sensor) or its last value ("freeze")."""

    def check(self, key: str = "sensor") -> None:
        for name in ("force_noise_std", "torque_noise_std", "cutoff_frequency", "dropout_start", "dropout_duration"):
            nonneg(getattr(self, name), f"{key}.{name}")
        require(self.dropout_mode in ("nan", "freeze"), f"{key}.dropout_mode", "'nan' or 'freeze'", self.dropout_mode)


# Where pack_reading writes each signal (module constants: compiled into the kernel). F_E and
# wrench_D_W are [moment; force], the force 3 entries after the moment.
_LAMBDA = READING.start("lambda")
_F_E = READING.start("F_E")
_F_E_FORCE = _F_E + 3
_WRENCH = READING.start("wrench_D_W")
_WRENCH_FORCE = _WRENCH + 3


@njit(cache=True)
def _raw_wrench(F_J, R_WD, map_J, map_g, weight_W):
    """M_J F_J + M_g (R_WD^T m g_W): the tared wrench at D in D (`raw_wrench_D_D`), compiled."""
    f_g = np.empty(3)  # the tool's weight in D
    for c in range(3):
        f_g[c] = R_WD[0, c] * weight_W[0] + R_WD[1, c] * weight_W[1] + R_WD[2, c] * weight_W[2]
    w = np.empty(6)
    for r in range(6):
        acc = 0.0
        for k in range(6):
            acc += map_J[r, k] * F_J[k]
        for k in range(3):
            acc += map_g[r, k] * f_g[k]
        w[r] = acc
    return w


@njit(cache=True)
def _measure_at(x, F_J, axes, points, R_M, p_M, map_J, map_g, weight_W):
    """(w, R_WD, p_WD): the tared wrench at D in D and the pose of D, at the plant state x."""
    R_WD, p_WD = pose(x[: axes.shape[0]], axes, points, R_M, p_M)
    return _raw_wrench(F_J, R_WD, map_J, map_g, weight_W), R_WD, p_WD


@njit(cache=True)
def _reading_at(x, F_J, axes, points, R_M, p_M, map_J, map_g, weight_W, n_W, out):
    """The reading (READING) into out from the plant state x, the weld's reaction F_J and the
    surface normal n_W at D: `_measure_at`, then `pack_reading`, in one call."""
    R_WD, _ = pose(x[: axes.shape[0]], axes, points, R_M, p_M)
    pack_reading(_raw_wrench(F_J, R_WD, map_J, map_g, weight_W), R_WD, n_W, out)


@njit(cache=True)
def pack_reading(w, R_WD, n_W, out):
    """out = [lambda; F_E; wrench_D_W] (READING) of the wrench w at D in D: lambda = f . n with
    n in D = R_WD^T n_W; F_E = w less lambda n on its force; wrench_D_W = w in W."""
    n_D = np.empty(3)
    for k in range(3):
        n_D[k] = R_WD[0, k] * n_W[0] + R_WD[1, k] * n_W[1] + R_WD[2, k] * n_W[2]
    lam = n_D[0] * w[3] + n_D[1] * w[4] + n_D[2] * w[5]
    out[_LAMBDA] = lam
    for k in range(6):
        out[_F_E + k] = w[k]
    for k in range(3):
        out[_F_E_FORCE + k] -= lam * n_D[k]
        out[_WRENCH + k] = R_WD[k, 0] * w[0] + R_WD[k, 1] * w[1] + R_WD[k, 2] * w[2]
        out[_WRENCH_FORCE + k] = R_WD[k, 0] * w[3] + R_WD[k, 1] * w[4] + R_WD[k, 2] * w[5]


MEASUREMENT = Layout(("w_D", 6), ("R_WD", 9), ("n_W", 3))
"""The sensor's measurement before any conditioning (18): the tared wrench at D in D
[moment; force], the tool-tip frame's orientation (row-major) and the surface normal at D."""


def _outputs_of_reading(system: LeafSystem, calc_reading, source) -> None:
    """Declares `lambda`, `F_E`, `wrench_D_W` (slices) and `reading` (13, one callback per
    sample) on system, in that order."""
    reading = []  # the packed port, declared last: the slices read it when they are evaluated

    def slice_of_reading(entries):
        def calc(context, output: BasicVector):
            output.SetFromVector(reading[0].Eval(context)[entries])

        return calc

    for name, size in READING:
        system.DeclareVectorOutputPort(name=name, size=size, calc=slice_of_reading(READING[name]),
                                       prerequisites_of_calc=source)
    reading.append(system.DeclareVectorOutputPort(name="reading", size=READING.size, calc=calc_reading,
                                                  prerequisites_of_calc=source))


class ForceTorqueSensor(LeafSystem):
    """The ideal F/T sensor: the weld's reaction wrench turned into lambda and F_E.

    Inputs  `reaction_forces` (the plant's, a list of SpatialForce), `plant_state` (the arm's
            [q; qdot], 10; the tool's pose at q from the plant's own screw axes, model/screw.py).
    Output  `reading` (13): lambda (1), F_E (6, tool-tip frame, [moment; force]) and
            wrench_D_W (6, the whole tared environment wrench at D, world frame), in the order
            of READING: one callback per plant sample, what the controller and the logger read.
    Outputs `lambda`, `F_E`, `wrench_D_W`: the same signals one by one (each a slice of
            `reading`, computed only when something reads it).
    Output  `measurement` (18, MEASUREMENT): what `reading` is computed from, for a
            SensorConditioning (noise, low-pass, dropout) to act on.
    A sensor with noise, a low-pass or a dropout is this and a SensorConditioning after it
    (`add_force_torque_sensor`).
    """

    def __init__(self, plant, config: SensorConfig | None = None, time_step: float = 0.001,
                 frame_name: str = TOOL_TIP_FRAME, surface=None):
        super().__init__()
        if config is not None and not is_ideal(config):
            raise ValueError("a sensor with noise, a low-pass or a dropout is a ForceTorqueSensor and a "
                             "SensorConditioning after it: use sensors.add_force_torque_sensor")
        # The surface normal that defines lambda: constant for a plane (world z by default).
        self._surface = surface
        self._n_const = surface.n.copy() if isinstance(surface, PlaneSurface) else (None if surface else np.array([0.0, 0.0, 1.0]))
        joint = plant.GetJointByName(SENSOR_JOINT)
        self._joint_index = int(joint.index())
        tool = joint.child_body()
        tip = plant.GetFrameByName(frame_name)
        if tip.body().index() != tool.index():
            raise ValueError(f"frame '{frame_name}' must be on the sensor's child body '{tool.name()}'")
        # Poses within the tool body B: joint child frame Jc, tip frame D, centre of mass.
        self._X_BJc = joint.frame_on_child().GetFixedPoseInBodyFrame()
        self._X_BD = tip.GetFixedPoseInBodyFrame()
        M_BBo_B = tool.default_spatial_inertia()
        self._mass = M_BBo_B.get_mass()
        self._p_BoBcm_B = M_BBo_B.get_com()
        self._gravity_W = plant.gravity_field().gravity_vector().copy()
        self._weight_W = self._mass * self._gravity_W
        self._map_J, self._map_g = self._reading_map()
        self._chain = ScrewChain.from_plant(plant, JOINT_NAMES, tip)
        c = self._chain  # what the compiled reading takes besides the inputs
        self._constants = (c.axes, c.points, c.R_M, c.p_M, self._map_J, self._map_g, self._weight_W)

        self._reaction_port = self.DeclareAbstractInputPort(
            name="reaction_forces", model_value=AbstractValue.Make([SpatialForce()])
        )
        self._state_port = self.DeclareVectorInputPort(name="plant_state", size=2 * len(JOINT_NAMES))
        source = {self._reaction_port.ticket(), self._state_port.ticket()}
        _outputs_of_reading(self, self.CalcReading, source)
        self.DeclareVectorOutputPort(name="measurement", size=MEASUREMENT.size, calc=self.CalcMeasurement,
                                     prerequisites_of_calc=source)
        self.DeclareVectorOutputPort(name="wrench_D", size=6, prerequisites_of_calc=source,  # what the wire carries
                                     calc=lambda c, out: out.SetFromVector(self._measure(c)[0]))

    def raw_wrench_D_D(self, context) -> np.ndarray:
        """The tared environment wrench on the tool at D, in the tool-tip frame, [moment; force].

        With the reaction F_CJc_Jc = [tau_J; f_J] at Jc, in Jc, and the tool's weight
        f_g = R_BW m g_W at its centre of mass, everything in B about Bo:
            f_env   = -(R_BJc f_J + f_g)
            tau_env = -(R_BJc tau_J + [p_BoJc]x R_BJc f_J + [p_BoBcm]x f_g)
        then shifted to D (tau_D = tau_env - [p_BoD]x f_env) and expressed in D. The map from
        [tau_J; f_J; f_g] to the result is linear and constant, built once (`_reading_map`).
        """
        return self._measure(context)[0]

    def pose_and_normal(self, q) -> tuple[np.ndarray, np.ndarray]:
        """(R_WD, n_W) at joint angles q (the encoders', say): D's orientation, the normal at D."""
        c = self._chain
        R_WD, p_WD = pose(np.ascontiguousarray(q, dtype=float), c.axes, c.points, c.R_M, c.p_M)
        return R_WD, (self._n_const if self._n_const is not None else self._surface.gradient(p_WD))

    def tool_pose(self, context) -> RigidTransform:
        """X_WD, the tool-tip frame's pose at the measured q."""
        c = self._chain
        R_WD, p_WD = pose(self._state_port.Eval(context)[: c.axes.shape[0]], c.axes, c.points, c.R_M, c.p_M)
        return RigidTransform(RotationMatrix(R_WD), p_WD)

    def _reading_map(self) -> tuple[np.ndarray, np.ndarray]:
        """(M_J 6x6, M_g 6x3): raw_wrench_D_D = M_J [tau_J; f_J] + M_g f_g_D, f_g_D the tool's
        weight in D."""

        def skew(p):
            return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])

        R_BJc = self._X_BJc.rotation().matrix()
        R_DB = self._X_BD.rotation().matrix().T
        P_J, P_cm, P_D = skew(self._X_BJc.translation()), skew(self._p_BoBcm_B), skew(self._X_BD.translation())
        # f_env = F_f @ [tau_J; f_J; f_g], tau_env (about Bo) = T_f @ [...], both in B.
        Z = np.zeros((3, 3))
        F_f = -np.hstack([Z, R_BJc, np.eye(3)])
        T_f = -np.hstack([R_BJc, P_J @ R_BJc, P_cm])
        T_D = T_f - P_D @ F_f
        M = np.vstack([R_DB @ T_D, R_DB @ F_f])
        return M[:, :6].copy(), M[:, 6:] @ R_DB.T  # f_g_B = R_BD f_g_D

    def _measure(self, context):
        """(w, R_WD, n_W): the tared wrench at D in D, the tip frame's orientation, the normal."""
        w, R_WD, p_WD = _measure_at(self._state_port.Eval(context), self._reaction(context), *self._constants)
        return w, R_WD, (self._n_const if self._n_const is not None else self._surface.gradient(p_WD))

    def _reaction(self, context) -> np.ndarray:
        """F_CJc_Jc of the weld, [tau_J; f_J]."""
        return self._reaction_port.Eval(context)[self._joint_index].get_coeffs()

    def CalcMeasurement(self, context, output: BasicVector):
        w, R_WD, n_W = self._measure(context)
        output.SetFromVector(MEASUREMENT.pack(w_D=w, R_WD=R_WD.ravel(), n_W=n_W))

    def CalcReading(self, context, output: BasicVector):
        """[lambda; F_E; wrench_D_W]: lambda = f . n; F_E the wrench at D in D less the normal
        force lambda n (expressed in D); wrench_D_W all of it in W. On a plane one compiled call
        from the measured q and the weld's reaction; on a curved surface the normal at D needs
        the measurement first."""
        if self._n_const is None:
            pack_reading(*self._measure(context), output.get_mutable_value())
            return
        _reading_at(self._state_port.Eval(context), self._reaction_port.Eval(context)[self._joint_index].get_coeffs(),
                    *self._constants, self._n_const, output.get_mutable_value())


def is_ideal(config: SensorConfig) -> bool:
    """No noise, no low-pass, no dropout: the ForceTorqueSensor alone."""
    return (config.force_noise_std == 0 and config.torque_noise_std == 0 and config.cutoff_frequency == 0
            and config.dropout_duration == 0)


class SensorConditioning(LeafSystem):
    """What a real sensor adds to the ideal measurement: noise, a first-order low-pass, a dropout.

    Input   `measurement` (18, MEASUREMENT: the ForceTorqueSensor's).
    Outputs `lambda`, `F_E`, `wrench_D_W`, `reading`: as the ForceTorqueSensor's, from the
            conditioned measurement.
    Noise (Gaussian) and the low-pass act on the tared wrench at D in the tool-tip frame, sampled
    at the plant step, without a step of delay: the filter's state keeps the reading shown over
    the last sample and the output combines it with the raw reading of the present one. A dropout
    (SensorConfig.dropout_*) makes the reading NaN, or freezes it at its last good value, over a
    window of time.
    """

    def __init__(self, config: SensorConfig, time_step: float = 0.001):
        super().__init__()
        self._noise_f = float(config.force_noise_std)
        self._noise_t = float(config.torque_noise_std)
        self._filtered = config.cutoff_frequency > 0 or self._noise_f > 0 or self._noise_t > 0
        self._alpha = float(np.exp(-2 * np.pi * config.cutoff_frequency * time_step)) if config.cutoff_frequency > 0 else 0.0
        self._rng = np.random.default_rng(config.seed)
        self._measurement = self.DeclareVectorInputPort(name="measurement", size=MEASUREMENT.size)
        source = {self._measurement.ticket()}
        if self._filtered:
            # [y (6): the reading shown over the last sample; n (6): the noise of this sample]
            self._state_index = self.DeclareDiscreteState(12)
            self.DeclarePeriodicDiscreteUpdateEvent(time_step, 0.0, self._UpdateFilter)
            source = source | {self.discrete_state_ticket(self._state_index)}
        # A dropout (a fault of the sensor): a discrete state [faulty, held reading (w, R_WD, n)]
        # set at each plant step, so that the outputs change at the plant's samples only.
        self._time_step = float(time_step)
        self._dropout = (float(config.dropout_start), float(config.dropout_start + config.dropout_duration))
        self._dropout_mode = config.dropout_mode
        if config.dropout_duration > 0:
            initial = np.concatenate([[float(self._faulty_at(0.0))], np.zeros(6), np.eye(3).ravel(), [0.0, 0.0, 1.0]])
            self._fault_index = self.DeclareDiscreteState(initial)
            self.DeclarePeriodicDiscreteUpdateEvent(time_step, 0.0, self._UpdateDropout)
            source = source | {self.discrete_state_ticket(self._fault_index)}
        else:
            self._fault_index = None
        _outputs_of_reading(self, self.CalcReading, source)
        self.DeclareVectorOutputPort(name="wrench_D", size=6, calc=lambda c, out: out.SetFromVector(self._measured(c)[0]),
                                     prerequisites_of_calc=source)

    def _raw(self, context):
        m = MEASUREMENT.split(self._measurement.Eval(context))
        return m["w_D"], m["R_WD"].reshape(3, 3), m["n_W"]

    def _filter(self, x, w):
        """The reading of a sample: y = a y_prev + (1 - a) (w + n), w the raw reading of this
        sample and n its noise (both in the state x = [y_prev; n])."""
        return self._alpha * x[:6] + (1.0 - self._alpha) * (w + x[6:])

    def _UpdateFilter(self, context, discrete_state):
        """At t_k: keep the reading shown over the sample that ends (so the filter runs on each
        sample's own raw reading, without a step of delay), and draw the next sample's noise."""
        x = context.get_discrete_state(self._state_index).value()
        y = self._filter(x, self._raw(context)[0])
        n = np.zeros(6)
        if self._noise_t > 0:
            n[:3] = self._rng.normal(0.0, self._noise_t, 3)
        if self._noise_f > 0:
            n[3:] = self._rng.normal(0.0, self._noise_f, 3)
        discrete_state.get_mutable_vector(self._state_index).SetFromVector(np.concatenate([y, n]))

    def _reading(self, context):
        """(w, R_WD, n_W) of the working sensor: raw, or noisy and filtered."""
        w, R_WD, n_W = self._raw(context)
        if self._filtered:
            w = self._filter(context.get_discrete_state(self._state_index).value(), w)
        return w, R_WD, n_W

    def _faulty_at(self, t: float) -> bool:
        start, end = self._dropout
        return start - 1e-9 <= t < end - 1e-9

    def faulty(self, context) -> bool:
        """Whether the sensor is in its dropout over the context's sample."""
        return self._fault_index is not None and context.get_discrete_state(self._fault_index).GetAtIndex(0) > 0.5

    def _UpdateDropout(self, context, discrete_state):
        """At t_k: the sample over [t_k, t_k+1) shows the plant at t_k+1; a dropout covers it
        when t_k+1 is in the window. The last good reading is held for the 'freeze' mode."""
        x = context.get_discrete_state(self._fault_index).value().copy()
        if x[0] < 0.5:
            w, R_WD, n_W = self._reading(context)
            x[1:7], x[7:16], x[16:19] = w, R_WD.ravel(), n_W
        x[0] = float(self._faulty_at(context.get_time() + self._time_step))
        discrete_state.get_mutable_vector(self._fault_index).SetFromVector(x)

    def _measured(self, context):
        """(w, R_WD, n_W) shown over the context's sample: the working sensor's, or in a dropout
        NaN or the last good reading."""
        if self.faulty(context):
            x = context.get_discrete_state(self._fault_index).value()
            w = np.full(6, np.nan) if self._dropout_mode == "nan" else x[1:7].copy()
            return w, x[7:16].reshape(3, 3).copy(), x[16:19].copy()
        return self._reading(context)

    def CalcReading(self, context, output: BasicVector):
        w, R_WD, n_W = self._measured(context)
        pack_reading(w, R_WD, n_W, output.get_mutable_value())


def add_force_torque_sensor(builder, plant, config: SensorConfig | None = None, time_step: float = 0.001,
                            frame_name: str = TOOL_TIP_FRAME, surface=None, name: str = "ft_sensor"):
    """Adds the F/T sensor of config to builder, reading the plant, and returns the system whose
    outputs (`lambda`, `F_E`, `wrench_D_W`, `reading`) are its reading: the ForceTorqueSensor
    itself (named `name`), or with noise, a low-pass or a dropout the SensorConditioning after it
    (named `name`; the sensor then `name`_ideal)."""
    config = config or SensorConfig()
    ideal = is_ideal(config)
    sensor = builder.AddNamedSystem(name if ideal else f"{name}_ideal",
                                    ForceTorqueSensor(plant, None, time_step, frame_name, surface))
    builder.Connect(plant.get_reaction_forces_output_port(), sensor.GetInputPort("reaction_forces"))
    arm = plant.GetJointByName(SENSOR_JOINT).model_instance()
    builder.Connect(plant.get_state_output_port(arm), sensor.GetInputPort("plant_state"))
    if ideal:
        return sensor
    conditioning = builder.AddNamedSystem(name, SensorConditioning(config, time_step))
    builder.Connect(sensor.GetOutputPort("measurement"), conditioning.GetInputPort("measurement"))
    return conditioning
