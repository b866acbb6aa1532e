"""
A base with mass, torque and friction: MuJoCo behind the simulated robot (``engine: mujoco``).

:class:`PhysicsBase` says which base and on what floor: a model shipped here or the user's
own MJCF file, the chassis mass and an off-centre payload, the tyres' friction, the wheel
servos' torque limit and gain, the floor's slope, and the true wheel radii (apart from the
nominal ones the controller and the encoder odometry use). :class:`MujocoPlant` builds the
MuJoCo model and steps it, one physics step at a time:

- the chassis is a free body on the floor (a plane; a slope tilts gravity instead, so the
  odom frame stays the floor's), carried by two wheels and a caster; the wheels
  are spheres where they touch the floor (one contact point each, so that turning does not
  scrub), their friction cone elliptic and hard (``impratio``), so that a wheel rolls
  unless the force it transmits exceeds its grip;
- each wheel has a PI velocity servo, as a motor driver runs it: torque kv (target - rate)
  plus kv / T_i times its integral, clipped at the torque limit (the integral held while
  the torque is clipped); MuJoCo's velocity actuator applies the proportional part
  implicitly, stable at any gain, and the integral rides on its target. The target is the
  command's wheel rate through the nominal mapping and the wheel speed limit, after the
  actuators' first-order lag and acceleration limit (the dead time is the caller's,
  :mod:`.robot`); the motor's rotor inertia through its gear is the joint's armature;
- a pose kick moves the chassis where it stands, a push is a force and torque on it for a
  while, a model error is a true wheel radius or track that is not the nominal one.

The state handed to the sensors (:class:`.plant.PlantState`) is the chassis pose on the
floor (yaw from its quaternion), its body twist, and the wheels' rates and angles, which
the encoders count. The same model and the same sequence of steps give the same numbers
to the bit (MuJoCo has no randomness of its own).
"""

from dataclasses import dataclass, fields
import logging
import math
from pathlib import Path
from typing import Any, List, NamedTuple, Optional, Tuple

from .model import DiffDriveGeometry, Pose2D, Twist2D, wrap_angle
from .plant import Actuators, PlantState, wheel_response

ENGINES = ('kinematic', 'mujoco')
GRAVITY = 9.81          # [m/s^2]
# [s] the contacts' time constant: stiff, so that a tyre sinks by micrometres and rolls on
# its radius (MuJoCo's default 0.02 s lets a Burger's tyre sink 0.35 mm, 0.5 % of its speed);
# at least two physics steps, which MuJoCo needs to stay stable
CONTACT_TIME = 0.004
# [s] MuJoCo steps at most this long: a coarser physics step (the simulator's 200 Hz
# default) is split into equal engine steps, so that the contacts stay as stiff
MAX_ENGINE_STEP = 0.001


class PhysicsError(ValueError):
    """A physics base that cannot be built: a bad parameter or a model file without its parts."""


@dataclass(frozen=True)
class ModelDefaults:
    """What a shipped model is made of besides the nominal geometry."""

    chassis_mass: float          # [kg] without the wheels
    chassis_size: Tuple[float, float, float]   # [m] half extents of the body box
    chassis_x: float             # [m] the box's centre ahead of the axle
    wheel_mass: float            # [kg] each
    caster_radius: float         # [m]
    casters: Tuple[float, ...]   # [m] each caster's position ahead of the axle
    torque_limit: float          # [N m] per wheel
    servo_gain: float            # [N m s/rad] proportional
    servo_integral_time: float   # [s] of the servo's integral term
    armature: float              # [kg m^2] the motor's rotor inertia seen at the wheel


MODELS = {
    # TurtleBot3 Burger class: about 1 kg, wheels 33 mm at 160 mm, a ball caster at the back,
    # Dynamixel XL430 servos (about 1.5 N m stall, a 258:1 gear behind a small rotor)
    'burger': ModelDefaults(0.9, (0.07, 0.07, 0.05), -0.032, 0.05, 0.01, (-0.081,),
                            1.5, 0.1, 0.05, 0.001),
    # an indoor base of 20 kg (Pioneer 3-DX class) on large wheels, a caster at the back: on
    # three points of contact every wheel carries its share of the load (a caster fore and
    # aft on a rigid chassis would carry it all and leave the wheels without grip)
    'heavy': ModelDefaults(20.0, (0.22, 0.18, 0.1), -0.08, 1.0, 0.03, (-0.25,),
                           10.0, 3.0, 0.1, 0.002),
}


class Setting(NamedTuple):
    """One physics parameter: the one place its range, unit and meaning are given."""

    name: str                 # the PhysicsBase field (its default is the field's)
    description: str
    minimum: Optional[float] = None
    maximum: Optional[float] = None
    unit: str = ''
    exclusive_minimum: bool = False
    choices: Tuple[str, ...] = ()


# the scenario file's physics section and the simulator node's physics.* parameters
SETTINGS = (
    Setting('engine', 'What moves the base: kinematic (the unicycle with its '
            "lag, scale and noise: the paper's model) or mujoco (a body with mass on "
            'tyres, wheel servos with a torque limit).', choices=ENGINES),
    Setting('model', 'mujoco: the base, burger (TurtleBot3 Burger class, about '
            '1 kg), heavy (20 kg, a caster at the back; give it its wheel radius and track) '
            'or the path of an MJCF file (.xml).'),
    Setting('mass', 'mujoco: the chassis mass without the wheels [kg]; 0: the '
            "model's.", 0.0, 1000.0, 'kg'),
    Setting('com_x', "mujoco: the chassis's centre of mass moved forward [m] from the "
            "model's.", -1.0, 1.0, 'm'),
    Setting('com_y', "mujoco: the chassis's centre of mass moved left [m] from the "
            "model's.", -1.0, 1.0, 'm'),
    Setting('payload', 'mujoco: an extra mass [kg] at (payload_x, payload_y).',
            0.0, 1000.0, 'kg'),
    Setting('payload_x', 'mujoco: the payload ahead of the axle [m].', -1.0, 1.0, 'm'),
    Setting('payload_y', 'mujoco: the payload left of the centre [m].', -1.0, 1.0, 'm'),
    Setting('friction', 'mujoco: sliding friction of tyre on floor.', 0.0, 5.0,
            exclusive_minimum=True),
    Setting('caster_drag', "mujoco: the rolling caster's drag per speed [N s/m].",
            0.0, 1000.0, 'N s/m'),
    Setting('torque_limit', "mujoco: each wheel servo's torque limit [N m]; 0: the "
            "model's.", 0.0, 1000.0, 'N m'),
    Setting('servo_gain', "mujoco: the wheel servos' proportional gain [N m s/rad]; "
            "0: the model's.", 0.0, 1e4, 'N m s/rad'),
    Setting('servo_integral_time', "mujoco: the wheel servos' integral time [s]; 0: "
            "the model's.", 0.0, 100.0, 's'),
    Setting('slope', "mujoco: the floor's slope [rad].", 0.0, 0.5, 'rad'),
    Setting('slope_heading', 'mujoco: the downhill direction in the odom frame [rad].',
            -math.pi, math.pi, 'rad'),
    Setting('wheel_radius_left', 'mujoco: the true left wheel radius [m]; 0: the '
            'nominal one (times a model_uncertainty scale).', 0.0, 10.0, 'm'),
    Setting('wheel_radius_right', 'mujoco: the true right wheel radius [m]; 0: the '
            'nominal one.', 0.0, 10.0, 'm'),
    Setting('track_width', 'mujoco: the true track [m]; 0: the nominal one.', 0.0, 10.0,
            'm'),
    Setting('left_joint', "mujoco, an MJCF file: the left wheel's hinge "
            '(driven by a velocity actuator).'),
    Setting('right_joint', "mujoco, an MJCF file: the right wheel's "
            'hinge.'),
    Setting('chassis', 'mujoco, an MJCF file: the body with the free joint.'),
)


# what builds a shipped model; an MJCF file has its own (slope and servos apply to both)
SHIPPED_ONLY = ('mass', 'com_x', 'com_y', 'payload', 'payload_x', 'payload_y', 'friction',
                'caster_drag', 'wheel_radius_left', 'wheel_radius_right', 'track_width')


def _refusal(setting: Setting, default: Any, value: Any) -> Optional[str]:
    """Return why ``value`` is no value of ``setting`` (None if it is one)."""
    if isinstance(default, str):
        if not isinstance(value, str):
            return f'must be a string, got {value!r}'
        if setting.choices and value not in setting.choices:
            return f'must be one of {", ".join(setting.choices)}, got {value!r}'
        return None
    if not isinstance(value, (int, float)) or isinstance(value, bool) or \
            not math.isfinite(value):
        return f'must be a finite number, got {value!r}'
    low_ok = value > setting.minimum if setting.exclusive_minimum else value >= setting.minimum
    if not (low_ok and value <= setting.maximum):
        bracket = '(' if setting.exclusive_minimum else '['
        unit = f' {setting.unit}' if setting.unit else ''
        return (f'must be in {bracket}{setting.minimum:g}, {setting.maximum:g}]{unit}, '
                f'got {value!r}')
    return None


@dataclass(frozen=True)
class PhysicsBase:
    """The physics of the simulated base (:data:`SETTINGS` says each field, in this order)."""

    engine: str = 'kinematic'
    model: str = 'burger'
    mass: float = 0.0
    com_x: float = 0.0
    com_y: float = 0.0
    payload: float = 0.0
    payload_x: float = 0.0
    payload_y: float = 0.0
    friction: float = 0.9
    caster_drag: float = 1.0
    torque_limit: float = 0.0
    servo_gain: float = 0.0
    servo_integral_time: float = 0.0
    slope: float = 0.0
    slope_heading: float = 0.0
    wheel_radius_left: float = 0.0
    wheel_radius_right: float = 0.0
    track_width: float = 0.0
    left_joint: str = 'left_wheel_joint'
    right_joint: str = 'right_wheel_joint'
    chassis: str = 'chassis'

    def __post_init__(self):
        for setting, field in zip(SETTINGS, fields(self)):
            why = _refusal(setting, field.default, getattr(self, setting.name))
            if why is not None:
                raise PhysicsError(f'{setting.name} {why}')
        if self.model not in MODELS and not self.model.endswith('.xml'):
            msg = (f'model must be one of {", ".join(MODELS)} or an MJCF file (.xml), '
                   f'got {self.model!r}')
            raise PhysicsError(msg)
        if self.model not in MODELS:
            for name in SHIPPED_ONLY:
                if getattr(self, name) != getattr(PhysicsBase, name):
                    msg = (f"{name} is for a shipped model: an MJCF file's bodies, masses and "
                           f'friction are its own (set {name} in the file)')
                    raise PhysicsError(msg)

    @property
    def physical(self) -> bool:
        """Return whether a physics engine moves the base (else the kinematic plant)."""
        return self.engine == 'mujoco'

    @property
    def defaults(self) -> ModelDefaults:
        """Return what the shipped model is built with (the Burger's for a user's file)."""
        return MODELS.get(self.model, MODELS['burger'])

    @property
    def wheel_torque_limit(self) -> Optional[float]:
        """Return each wheel servo's torque limit [N m]; None for a file's (its own)."""
        if self.torque_limit > 0.0:
            return self.torque_limit
        return self.defaults.torque_limit if self.model in MODELS else None


_WARNINGS: List[str] = []    # what MuJoCo warned of since check_model cleared it
_CHECKING = [False]          # check_model is building a base: its warnings are its error


def _warned(text: str) -> None:
    """Take a MuJoCo warning: logged once per text (MuJoCo would write MUJOCO_LOG.TXT)."""
    text = text.strip()
    if text not in _WARNINGS and not _CHECKING[0]:
        logging.getLogger(__name__).warning('MuJoCo: %s', text)
    _WARNINGS.append(text)


def _mujoco():
    """Return the MuJoCo module, imported on first use (0.3 s that a kinematic run is spared)."""
    import mujoco
    if mujoco.get_mju_user_warning() is None:
        # its default writes a log file into the working directory, unasked
        mujoco.set_mju_user_warning(_warned)
    return mujoco


def mujoco_version() -> str:
    """Return the version of the MuJoCo library in use."""
    return _mujoco().__version__


def check_model(base: PhysicsBase, nominal: DiffDriveGeometry) -> None:
    """
    Build the base's model once, so that a bad one is refused before a run starts.

    :raises PhysicsError: for an MJCF file that cannot be read or lacks its parts, and for
        a base MuJoCo warns of as it is built (a wheel a kilometre across: an inertia
        matrix it cannot solve)
    """
    if base.physical:
        if base.model not in MODELS and not Path(base.model).expanduser().is_file():
            raise PhysicsError(f'model is no file: {base.model!r}')
        _mujoco()
        _WARNINGS.clear()
        _CHECKING[0] = True
        try:
            MujocoPlant(base, nominal, 0.001, Pose2D(0.0, 0.0, 0.0), 0.0).step_engine(1)
        finally:
            _CHECKING[0] = False
        if _WARNINGS:
            msg = f'model: MuJoCo cannot simulate this base: {_WARNINGS[0]}'
            raise PhysicsError(msg)


def unsupported_events(base: PhysicsBase, events) -> Optional[Tuple[int, str]]:
    """
    Return (index, why) of the first disturbance the base's engine cannot apply, else None.

    The kinematic plant adds velocities and has no forces; the physics engine moves the
    base with forces only, and builds its true geometry once, at the start.
    """
    for index, event in enumerate(events):
        kind = type(event).__name__
        if not base.physical and kind == 'Push':
            return index, ('push is a force, which needs the physics engine (physics.engine: '
                           'mujoco); the kinematic base takes a velocity disturbance')
        if base.physical and kind == 'VelocityDisturbance':
            return index, ('velocity is not for the physics engine, which moves the base by '
                           'forces: give a push {force_x, force_y, torque}')
        if base.physical and kind == 'ModelUncertainty' and not (
                event.start == 0.0 and event.end == math.inf):
            return index, ('model_uncertainty must hold from 0 for the whole run with the '
                           'physics engine, which builds the true wheels once (start 0, no end)')
    return None


def true_geometry(base: PhysicsBase, nominal: DiffDriveGeometry,
                  scales: Tuple[float, float] = (1.0, 1.0)) -> Tuple[float, float, float]:
    """
    Return the true left and right wheel radii and track [m].

    Each is the one the base gives, else the nominal one times ``scales`` (the model
    uncertainty of the scenario: wheel radius, track width).
    """
    radius = nominal.wheel_radius * scales[0]
    return (base.wheel_radius_left or radius, base.wheel_radius_right or radius,
            base.track_width or nominal.track_width * scales[1])


def model_xml(base: PhysicsBase, nominal: DiffDriveGeometry, step: float,
              scales: Tuple[float, float] = (1.0, 1.0)) -> str:
    """Return the MJCF of a shipped model with the base's parameters (see the module doc)."""
    d = base.defaults
    left, right, track = true_geometry(base, nominal, scales)
    axle = max(left, right)
    mass = base.mass or d.chassis_mass
    torque, gain = base.torque_limit or d.torque_limit, base.servo_gain or d.servo_gain
    gx, gy, gz = gravity(base)
    sx, sy, sz = d.chassis_size
    payload = ''
    if base.payload > 0.0:
        payload = (f'<geom name="payload" type="box" size="0.02 0.02 0.02" '
                   f'pos="{base.payload_x} {base.payload_y} {sz}" mass="{base.payload}" '
                   f'contype="0" conaffinity="0"/>')
    casters = ''.join(
        f'<body name="caster{k}" pos="{x} 0 {d.caster_radius - axle}">'
        f'<joint name="caster{k}_ball" type="ball" '
        f'damping="{base.caster_drag * d.caster_radius ** 2}"/>'
        f'<geom name="caster{k}" type="sphere" size="{d.caster_radius}" mass="{0.01 * mass}" '
        f'friction="1 0.005 0.0001"/></body>' for k, x in enumerate(d.casters))
    wheel = ('<body name="{side}_wheel" pos="0 {y} 0">'
             '<joint name="{side}_wheel_joint" type="hinge" axis="0 1 0" armature="{a}"/>'
             '<geom name="{side}_tyre" type="sphere" size="{r}" mass="{m}" '
             'friction="{mu} 0.005 0.0001"/></body>')
    wheels = ''.join(wheel.format(side=side, y=y, r=r, m=d.wheel_mass, mu=base.friction,
                                  a=d.armature)
                     for side, y, r in (('left', 0.5 * track, left),
                                        ('right', -0.5 * track, right)))
    return f"""<mujoco model="ddt_{base.model}">
  <option timestep="{step}" integrator="implicitfast" cone="elliptic" impratio="10"
          noslip_iterations="10" gravity="{gx} {gy} {gz}"/>
  <default><geom solref="{max(CONTACT_TIME, 2.0 * step)} 1" solimp="0.95 0.99 0.001"/></default>
  <worldbody>
    <!-- MuJoCo takes the greater friction of two geoms: the floor's is none, so that the
         tyres' and the caster's own hold -->
    <geom name="floor" type="plane" size="500 500 0.1" friction="0 0 0"/>
    <body name="chassis" pos="0 0 {axle}">
      <freejoint name="base"/>
      <geom name="body" type="box" size="{sx} {sy} {sz}"
            pos="{d.chassis_x + base.com_x} {base.com_y} {sz}"
            mass="{mass}" contype="0" conaffinity="0"/>
      {payload}
      {wheels}
      {casters}
    </body>
  </worldbody>
  <actuator>
    <velocity name="left_motor" joint="left_wheel_joint" kv="{gain}" forcelimited="true"
              forcerange="{-torque} {torque}"/>
    <velocity name="right_motor" joint="right_wheel_joint" kv="{gain}" forcelimited="true"
              forcerange="{-torque} {torque}"/>
  </actuator>
</mujoco>"""


def _is_velocity_servo(model, actuator: int) -> bool:
    """Return whether an actuator is MuJoCo's velocity servo (force kv (ctrl - qvel))."""
    mujoco = _mujoco()
    return (model.actuator_gaintype[actuator] == mujoco.mjtGain.mjGAIN_FIXED and
            model.actuator_biastype[actuator] == mujoco.mjtBias.mjBIAS_AFFINE and
            model.actuator_gainprm[actuator, 0] > 0.0 and
            model.actuator_biasprm[actuator, 0] == 0.0 and
            model.actuator_biasprm[actuator, 1] == 0.0 and
            model.actuator_biasprm[actuator, 2] == -model.actuator_gainprm[actuator, 0])


def gravity(base: PhysicsBase) -> Tuple[float, float, float]:
    """Return gravity [m/s^2] in the floor's frame: the slope tilts it downhill."""
    along = GRAVITY * math.sin(base.slope)
    return (along * math.cos(base.slope_heading), along * math.sin(base.slope_heading),
            -GRAVITY * math.cos(base.slope))


def yaw_of(quaternion) -> float:
    """Return the heading [rad] of a (w, x, y, z) quaternion, the rotation about z."""
    w, x, y, z = quaternion
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


class MujocoPlant:
    """The MuJoCo model of one base, stepped one physics step at a time (module doc)."""

    def __init__(self, base: PhysicsBase, nominal: DiffDriveGeometry, step: float,
                 pose: Pose2D, speed: float, actuators: Actuators = Actuators(),
                 scales: Tuple[float, float] = (1.0, 1.0)):
        """
        Build the model and put the base at ``pose``, moving straight at ``speed`` [m/s].

        :param step: [s] the physics step (split into engine steps of at most
            MAX_ENGINE_STEP, the model's timestep)
        :param scales: the scenario's model uncertainty (wheel radius, track) at the start
        :raises PhysicsError: for a model file that cannot be read or lacks its parts
        """
        self.base, self.nominal, self.actuators, self.step_length = base, nominal, \
            actuators, step
        self._substeps = max(1, math.ceil(step / MAX_ENGINE_STEP - 1e-9))
        self.engine_step = step / self._substeps
        self._mj = mujoco = _mujoco()
        if base.model in MODELS:
            model = mujoco.MjModel.from_xml_string(model_xml(base, nominal, self.engine_step,
                                                             scales))
        else:
            path = Path(base.model).expanduser()
            try:
                model = mujoco.MjModel.from_xml_path(str(path))
            except (ValueError, OSError) as error:    # MuJoCo's parse errors are ValueError
                raise PhysicsError(f'model {str(path)!r}: {str(error).strip()}') from None
            model.opt.timestep = self.engine_step
            model.opt.gravity[:] = gravity(base)
        self.model, self.data = model, mujoco.MjData(model)
        self._find_parts()
        left, right, track = self.true_geometry = true_geometry(base, nominal, scales)
        self._servo_settings()
        self._place(pose, speed, (left, right))
        self._targets = tuple(float(v) for v in self.data.qvel[self._wheel_dofs])
        self._command: Optional[Twist2D] = None
        self._wanted = self._targets     # [rad/s] the wheel rates the command asks for
        self._integral = [0.0, 0.0]      # [N m] the servos' integral terms
        self._force = (0.0, 0.0, 0.0)
        self._state: Optional[PlantState] = None

    def _find_parts(self) -> None:
        """Find the chassis's free joint and the wheels' joints and servos by name."""
        base, model = self.base, self.model
        chassis = self._mj.mj_name2id(model, self._mj.mjtObj.mjOBJ_BODY, base.chassis)
        if chassis < 0:
            raise PhysicsError(f'model {base.model!r} has no body {base.chassis!r}')
        free = [j for j in range(model.njnt) if model.jnt_bodyid[j] == chassis and
                model.jnt_type[j] == self._mj.mjtJoint.mjJNT_FREE]
        if not free:
            raise PhysicsError(f'model {base.model!r}: body {base.chassis!r} has no free joint')
        self._chassis = chassis
        self._free_qpos = model.jnt_qposadr[free[0]]
        self._free_dof = model.jnt_dofadr[free[0]]
        joints, actuators = [], []
        for name in (base.left_joint, base.right_joint):
            joint = self._mj.mj_name2id(model, self._mj.mjtObj.mjOBJ_JOINT, name)
            if joint < 0 or model.jnt_type[joint] != self._mj.mjtJoint.mjJNT_HINGE:
                raise PhysicsError(f'model {base.model!r} has no hinge joint {name!r}')
            servo = [a for a in range(model.nu) if model.actuator_trnid[a, 0] == joint and
                     model.actuator_trntype[a] == self._mj.mjtTrn.mjTRN_JOINT]
            if not servo or not _is_velocity_servo(model, servo[0]):
                raise PhysicsError(f'model {base.model!r}: no velocity actuator drives joint '
                                   f'{name!r} (<velocity joint="{name}" kv="..."/>)')
            joints.append(joint)
            actuators.append(servo[0])
        self._wheel_qpos = [int(model.jnt_qposadr[j]) for j in joints]
        self._wheel_dofs = [int(model.jnt_dofadr[j]) for j in joints]
        self._servos = [int(a) for a in actuators]

    def _servo_settings(self) -> None:
        """Take each servo's gain and torque limit, the base's where it gives them."""
        base, model, d = self.base, self.model, self.base.defaults
        for a in self._servos:
            if base.servo_gain > 0.0:
                model.actuator_gainprm[a, 0] = base.servo_gain
                model.actuator_biasprm[a, 2] = -base.servo_gain
            if base.torque_limit > 0.0:
                model.actuator_forcelimited[a] = 1
                model.actuator_forcerange[a] = -base.torque_limit, base.torque_limit
        self._gains = [float(model.actuator_gainprm[a, 0]) for a in self._servos]
        self._limits = [float(model.actuator_forcerange[a, 1]) if model.actuator_forcelimited[a]
                        else math.inf for a in self._servos]
        integral_time = base.servo_integral_time or d.servo_integral_time
        self._integral_rate = [gain / integral_time * self.engine_step for gain in self._gains]

    def _place(self, pose: Pose2D, speed: float, radii: Tuple[float, float]) -> None:
        data, q = self.data, self._free_qpos
        self._mj.mj_resetData(self.model, data)
        half = 0.5 * pose.theta
        data.qpos[q:q + 2] = pose.x, pose.y
        if self.base.model in MODELS:
            data.qpos[q + 2] = max(radii)
        data.qpos[q + 3:q + 7] = math.cos(half), 0.0, 0.0, math.sin(half)
        v = self._free_dof
        data.qvel[v:v + 2] = speed * math.cos(pose.theta), speed * math.sin(pose.theta)
        data.qvel[self._wheel_dofs] = [speed / r for r in radii]
        self._mj.mj_forward(self.model, data)

    # --- stepping -------------------------------------------------------------------------

    def step(self, command: Optional[Twist2D], force: Tuple[float, float, float]) -> None:
        """
        Advance one physics step under ``command`` (None: the wheels keep their targets).

        :param force: (f_x, f_y [N], torque about z [N m]) on the chassis, odom frame
        """
        if command is not None:
            if command is not self._command:
                self._command = command
                self._wanted = self.nominal.limit_wheel_speeds(
                    *self.nominal.wheel_speeds(command))
            if self.actuators.ideal:
                self._targets = self._wanted
            else:
                self._targets = tuple(wheel_response(rate, target, self.step_length,
                                                     self.actuators)[0]
                                      for rate, target in zip(self._targets, self._wanted))
        data = self.data
        qvel, torque, ctrl, integral = data.qvel, data.actuator_force, data.ctrl, self._integral
        if force != self._force:
            self._force = force
            applied = data.xfrc_applied[self._chassis]
            applied[0], applied[1], applied[5] = force
        for _ in range(self._substeps):
            for i in (0, 1):
                # the PI servo's integral, a torque, rides on the velocity actuator's target;
                # it is held while the torque is at its limit (no wind-up)
                limit, target = self._limits[i], self._targets[i]
                if abs(torque[self._servos[i]]) < limit:
                    integral[i] = min(max(integral[i] + self._integral_rate[i] *
                                          (target - qvel[self._wheel_dofs[i]]), -limit), limit)
                ctrl[self._servos[i]] = target + integral[i] / self._gains[i]
            self._mj.mj_step(self.model, data)
        self._state = None

    def step_engine(self, steps: int) -> None:
        """Step the engine alone for ``steps`` physics steps, the servos held (its cost)."""
        for _ in range(steps * self._substeps):
            self._mj.mj_step(self.model, self.data)
        self._state = None

    def kick(self, x: float, y: float, theta: float) -> None:
        """Move the chassis by (x, y) [m] and turn it by theta [rad] where it stands."""
        data, q = self.data, self._free_qpos
        pose = self.state.pose
        turned = wrap_angle(pose.theta + theta)
        data.qpos[q] += x
        data.qpos[q + 1] += y
        half = 0.5 * (turned - pose.theta)
        w0, x0, y0, z0 = data.qpos[q + 3:q + 7]
        c, s = math.cos(half), math.sin(half)       # a turn about the floor's normal
        data.qpos[q + 3:q + 7] = (c * w0 - s * z0, c * x0 - s * y0, c * y0 + s * x0,
                                  c * z0 + s * w0)
        v = self._free_dof
        vx, vy = data.qvel[v], data.qvel[v + 1]
        ct, st = math.cos(theta), math.sin(theta)
        data.qvel[v:v + 2] = ct * vx - st * vy, st * vx + ct * vy
        self._mj.mj_forward(self.model, data)
        self._state = None

    # --- what the sensors see ---------------------------------------------------------------

    @property
    def state(self) -> PlantState:
        """Return the chassis pose and body twist and the wheels' rates and angles now."""
        if self._state is None:
            data, q, v = self.data, self._free_qpos, self._free_dof
            qpos, qvel = data.qpos, data.qvel
            theta = yaw_of(qpos[q + 3:q + 7].tolist())
            vx, vy = float(qvel[v]), float(qvel[v + 1])
            twist = Twist2D(vx * math.cos(theta) + vy * math.sin(theta), float(qvel[v + 5]))
            (lw, rw), (la, ra) = self._wheel_dofs, self._wheel_qpos
            self._state = PlantState(Pose2D(float(qpos[q]), float(qpos[q + 1]), theta), twist,
                                     (float(qvel[lw]), float(qvel[rw])),
                                     (float(qpos[la]), float(qpos[ra])), self.torques)
        return self._state

    @property
    def torques(self) -> Tuple[float, float]:
        """Return the wheel servos' torques [N m] of the last step (left, right)."""
        forces = self.data.actuator_force[self._servos]
        return float(forces[0]), float(forces[1])
