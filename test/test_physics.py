"""
The MuJoCo base against what a roboticist checks on a new simulated robot.

Each test drives the plant itself (:class:`MujocoPlant`, one 1 ms step at a time) open
loop, or the whole offline run, and compares with the mechanics it should obey:

- straight: the ground speed is the wheel rate times the radius, within the servo's error;
- on the spot: the base turns about its axle's centre at r (w_r - w_l) / L;
- a slope: servos too weak to hold the base let it roll downhill, strong ones hold it, and
  an open-loop base driving across the slope leaves its straight line;
- a push: sideways beyond the tyres' grip it slides the base, within it the tyres hold;
- a torque limit caps the acceleration at what the torque can give the mass;
- the shipped circle on the Burger model, with encoder odometry, as accurate as on the
  kinematic engine (within a millimetre per axis), and the same run twice to the bit;
- a model of the user's own (an MJCF file) runs as the shipped one it was written from,
  and files without their parts are refused with the part named.
"""

from dataclasses import replace
import math

from diff_drive_tracking.boundary.scenario_file import find_scenario, load_scenario, ScenarioError
from diff_drive_tracking.core.model import DiffDriveGeometry, Pose2D, Twist2D, wrap_angle
from diff_drive_tracking.core.physics import (GRAVITY, model_xml, MODELS, MujocoPlant,
                                              PhysicsBase, PhysicsError)
from diff_drive_tracking.core.robot import SimulatedRobot
from diff_drive_tracking.core.simulation import simulate
import numpy as np
import pytest
import yaml

BURGER = DiffDriveGeometry(wheel_radius=0.033, track_width=0.16, max_wheel_speed=6.67)
HEAVY = DiffDriveGeometry(wheel_radius=0.08, track_width=0.45, max_wheel_speed=12.0)
STEP = 0.001   # [s]


def plant(geometry=BURGER, **physics) -> MujocoPlant:
    return MujocoPlant(PhysicsBase(engine='mujoco', **physics), geometry, STEP,
                       Pose2D(0.0, 0.0, 0.0), 0.0)


def drive(base: MujocoPlant, command: Twist2D, seconds: float, force=(0.0, 0.0, 0.0)):
    """Step ``base`` under one command; return the states of every step."""
    states = []
    for _ in range(int(round(seconds / STEP))):
        base.step(command, force)
        states.append(base.state)
    return states


def total_mass(base: MujocoPlant) -> float:
    return float(np.sum(base.model.body_mass))


@pytest.mark.parametrize('model, geometry, speed', [('burger', BURGER, 0.15),
                                                    ('heavy', HEAVY, 0.5)])
def test_straight_the_ground_speed_is_the_wheel_rate_times_the_radius(model, geometry,
                                                                      speed):
    base = plant(geometry, model=model)
    states = drive(base, Twist2D(speed, 0.0), 4.0)[2000:]      # after the start
    ground = np.mean([s.twist.v for s in states])
    wheels = np.mean([0.5 * (s.wheels[0] + s.wheels[1]) for s in states])
    # the tyre sinks by micrometres: it rolls on its radius to 0.02 % (measured 0.012 %)
    assert ground == pytest.approx(wheels * geometry.wheel_radius, rel=2e-4)
    # and the servo holds the commanded rate (its integral term: no steady error)
    assert wheels == pytest.approx(speed / geometry.wheel_radius, rel=1e-3)
    assert abs(states[-1].pose.y) < 1e-6 and abs(states[-1].pose.theta) < 1e-5


def test_on_the_spot_it_turns_about_the_axle_centre_at_the_wheels_rate():
    base = plant()
    rate = 1.0                                                   # [rad/s]
    states = drive(base, Twist2D(0.0, rate), 4.0)
    turned = sum(wrap_angle(b.pose.theta - a.pose.theta)
                 for a, b in zip(states[2000:], states[2001:]))
    spins = [(s.wheels[1] - s.wheels[0]) * BURGER.wheel_radius / BURGER.track_width
             for s in states[2000:]]
    assert turned / (len(states[2001:]) * STEP) == pytest.approx(np.mean(spins), rel=1e-3)
    assert np.mean(spins) == pytest.approx(rate, rel=1e-3)
    end = states[-1].pose
    assert math.hypot(end.x, end.y) < 1e-3      # the axle's centre stays where it was


def hold_torque(base: MujocoPlant, slope: float) -> float:
    """Return the torque per wheel [N m] that holds the base still on the slope."""
    return 0.5 * total_mass(base) * GRAVITY * math.sin(slope) * BURGER.wheel_radius


def test_on_a_slope_weak_servos_roll_downhill_and_strong_ones_hold():
    slope = math.radians(5.0)
    downhill = {'slope': slope, 'slope_heading': 0.0}           # +x is downhill
    needed = hold_torque(plant(), slope)                        # 0.014 N m per wheel
    weak = plant(torque_limit=0.3 * needed, **downhill)
    rolled = drive(weak, Twist2D(0.0, 0.0), 2.0)[-1].pose
    # a net force of 0.7 m g sin(slope) for 2 s on the base and its motors' inertia through
    # their gears (as much again as its mass): decimetres (measured 0.34 m), where the
    # servos' compliance is micrometres
    assert rolled.x > 0.1
    strong = plant(**downhill)                                  # the Burger's 1.5 N m
    held = drive(strong, Twist2D(0.0, 0.0), 2.0)[-1].pose
    assert abs(held.x) < 1e-3 and abs(held.y) < 1e-4


def test_an_open_loop_base_driving_across_a_slope_leaves_its_line():
    across = Twist2D(0.2, 0.0)                                  # along +x for 2 m
    flat = drive(plant(), across, 10.0)[-1].pose
    sloped = drive(plant(slope=math.radians(5.0), slope_heading=-0.5 * math.pi), across,
                   10.0)[-1].pose
    assert abs(flat.y) < 1e-4 and abs(flat.theta) < 1e-4
    # the load moves to the downhill wheel and the centre of mass behind the axle swings
    # the base round (measured 51 mm, 26 mrad): the straight line is lost
    assert abs(sloped.y) > 0.02 and abs(sloped.theta) > 0.01


def test_a_push_beyond_the_tyres_grip_slides_the_base_and_one_within_it_does_not():
    base = plant()
    grip = 0.9 * total_mass(base) * GRAVITY                     # [N] friction 0.9
    for force, moved in ((0.3 * grip, False), (2.0 * grip, True)):
        base = plant()
        drive(base, Twist2D(0.0, 0.0), 0.5)                     # settle on the floor
        drive(base, Twist2D(0.0, 0.0), 0.3, force=(0.0, force, 0.0))
        after = drive(base, Twist2D(0.0, 0.0), 1.0)[-1].pose
        if moved:
            assert after.y > 0.05
        else:
            assert abs(after.y) < 1e-3


def wheel_inertia(base: MujocoPlant) -> float:
    """Return a wheel's inertia about its axle with its motor's through the gear [kg m^2]."""
    model = base.model
    dof = base._wheel_dofs[0]
    body = model.dof_bodyid[dof]
    return float(model.dof_armature[dof] + model.body_inertia[body][1])


@pytest.mark.parametrize('limit', [0.01, 0.03])
def test_a_torque_limit_caps_the_acceleration(limit):
    base = plant(torque_limit=limit)
    states = drive(base, Twist2D(0.2, 0.0), 0.6)
    speeds = np.array([s.twist.v for s in states])
    acceleration = np.max(np.diff(speeds[50:]) / STEP)        # after the first contact
    # two wheels' force 2 tau / r moves the mass and, through the tyres, turns the wheels
    # and the motors (the inertia of each as J / r^2 of mass, here twice the base's)
    r = BURGER.wheel_radius
    bound = 2.0 * limit / r / (total_mass(base) + 2.0 * wheel_inertia(base) / r ** 2)
    assert acceleration == pytest.approx(bound, rel=0.05)     # less the caster's drag
    assert acceleration <= bound
    assert max(abs(t) for s in states for t in s.efforts) <= limit + 1e-12
    # with the Burger's own 1.5 N m the same step is over in a fraction of the time
    fast = drive(plant(), Twist2D(0.2, 0.0), 0.6)
    assert next(i for i, s in enumerate(fast) if s.twist.v > 0.19) < \
        next((i for i, s in enumerate(states) if s.twist.v > 0.19), len(states)) / 3


def test_the_burger_tracks_the_shipped_circle_as_on_the_kinematic_engine():
    physical = load_scenario('burger_circle')
    kinematic = replace(physical, physics=PhysicsBase())
    on_physics, on_kinematic = simulate(physical).metrics, simulate(kinematic).metrics
    # measured: 0.83 / 1.36 mm on MuJoCo against 0.19 / 1.22 mm kinematic; the encoders'
    # odometry drifts from the truth by about 1.5 mm over the run (the tyres creep)
    assert on_physics.rmse_x < on_kinematic.rmse_x + 1e-3
    assert on_physics.rmse_y < on_kinematic.rmse_y + 1e-3
    assert on_physics.max_position_error < 0.02


def test_a_physics_run_twice_is_the_same_run_to_the_bit(tmp_path):
    from shortened import short_scenario
    path = short_scenario(tmp_path, 'burger_circle', 8.0)
    first, second = simulate(load_scenario(path)), simulate(load_scenario(path))
    for a, b in zip(first.log, second.log):
        assert np.array_equal(a, b)


@pytest.mark.ros
def test_a_lockstep_run_through_the_nodes_is_the_offline_physics_run(tmp_path):
    """
    The simulator node steps the same MuJoCo model as the offline runner: the same poses.

    With the dead time and lag identified, the two differ by the reference's jerk: once the
    identified dead time is not a whole number of control periods (on this base about 1 ms)
    the controller shifts the reference between samples, to third order offline (the
    trajectory's exact derivatives) and to second order through the nodes (the reference
    stream carries no jerk); measured over 20 s, 9e-6 m at most. Configured, they agree.
    """
    from diff_drive_tracking.studies.harness import run_in_process
    from shortened import short_scenario
    shipped = yaml.safe_load(find_scenario('burger_circle').read_text())
    path = short_scenario(tmp_path, 'burger_circle', 8.0,
                          controller=dict(shipped['controller'], actuator_identification=False))
    node = run_in_process(path, timeout=240.0)
    offline = simulate(load_scenario(path))
    assert node.steps == offline.metrics.samples
    for field, value in offline.metrics.as_dict().items():
        assert getattr(node.metrics, field) == pytest.approx(value, abs=1e-9), field


def test_a_model_file_of_the_user_runs_as_the_shipped_model_it_was_written_from(tmp_path):
    path = tmp_path / 'base.xml'
    path.write_text(model_xml(PhysicsBase(engine='mujoco'), BURGER, STEP))
    shipped = drive(plant(), Twist2D(0.15, 0.4), 1.0)
    own = drive(plant(model=str(path)), Twist2D(0.15, 0.4), 1.0)
    assert own[-1] == shipped[-1]


def motor_instead_of_servo(text: str) -> str:
    """Drive the right wheel with a bare torque motor instead of a velocity servo."""
    start = text.index('<velocity name="right_motor"')
    end = text.index('/>', start) + 2
    return text[:start] + '<motor name="right_motor" joint="right_wheel_joint"/>' + text[end:]


@pytest.mark.parametrize('edit, says', [
    (lambda t: t.replace('left_wheel_joint"', 'left_axle"'),
     "no hinge joint 'left_wheel_joint'"),
    (motor_instead_of_servo, "no velocity actuator drives joint 'right_wheel_joint'"),
    (lambda t: t.replace('<freejoint name="base"/>', ''), "body 'chassis' has no free joint"),
    (lambda t: t.replace('<mujoco model', '<mujoc model'), "model '.*base.xml': "),
])
def test_a_model_file_without_its_parts_is_refused_naming_the_part(tmp_path, edit, says):
    path = tmp_path / 'base.xml'
    path.write_text(edit(model_xml(PhysicsBase(engine='mujoco'), BURGER, STEP)))
    with pytest.raises(PhysicsError, match=says):
        plant(model=str(path))


def test_a_scenario_says_where_its_physics_is_wrong(tmp_path, monkeypatch):
    cases = {
        'physics: {engine: mujoco, mass: -1}': 'physics.mass must be in [0, 1000] kg',
        'physics: {engine: mujoco, model: /no/such/base.xml}': 'physics.model is no file',
        'physics: {engine: mujoco, model: tricycle}': 'physics.model must be one of burger',
        'physics: {engine: warp}': 'physics.engine must be one of kinematic, mujoco',
        'physics: {engine: mujoco, model: own.xml, mass: 3}':
            'physics.mass is for a shipped model',
        ('physics: {engine: mujoco}\ndisturbances: [{type: velocity, start: 1, duration: 1, '
         'linear: 0.1}]'): 'disturbances[0].type velocity is not for the physics engine',
        'disturbances: [{type: push, start: 1, duration: 1, force_x: 5}]':
            'disturbances[0].type push is a force, which needs the physics engine',
        # MuJoCo warns of it (an inertia it cannot solve): the warning is the error, and
        # MuJoCo writes no MUJOCO_LOG.TXT into the working directory
        'robot: {wheel_radius: 1.0e+6}\nphysics: {engine: mujoco}':
            'physics.model: MuJoCo cannot simulate this base: Inertia matrix is too close',
    }
    monkeypatch.chdir(tmp_path)
    path = tmp_path / 'base.yaml'
    for section, says in cases.items():
        path.write_text('name: b\ntrajectory: {type: circle}\nduration: 1\ncontrol_rate: 50\n'
                        + section + '\n')
        with pytest.raises(ScenarioError) as refused:
            load_scenario(str(path))
        assert says in str(refused.value), (section, str(refused.value))
    assert not (tmp_path / 'MUJOCO_LOG.TXT').exists()


def test_the_shipped_models_are_what_their_notes_say():
    assert set(MODELS) == {'burger', 'heavy'}
    burger, heavy = plant(), plant(HEAVY, model='heavy')
    assert 0.9 < total_mass(burger) < 1.2
    assert 10.0 <= total_mass(heavy) <= 30.0
    # each stands on its two tyres and its caster, every one of them loaded
    for base in (burger, heavy):
        drive(base, Twist2D(0.0, 0.0), 0.5)
        assert base.data.ncon == 3


@pytest.mark.ros
@pytest.mark.parametrize('overrides, message', [
    ({'physics.engine': 'mujoco', 'physics.model': '/no/such/base.xml'},
     "parameter 'physics.model' is no file: '/no/such/base.xml'"),
    ({'physics.engine': 'mujoco', 'physics.model': 'tricycle'},
     "parameter 'physics.model' must be one of burger, heavy or an MJCF file (.xml)"),
    ({'physics.engine': 'mujoco', 'physics.model': 'own.xml', 'physics.mass': 3.0},
     "parameter 'physics.mass' is for a shipped model"),
])
def test_the_simulator_node_refuses_a_physics_it_cannot_build_at_start_up(
        ros_context, overrides, message):
    from diff_drive_tracking.nodes.parameters import ParameterError
    from diff_drive_tracking.nodes.simulator import Simulator
    from rclpy.parameter import Parameter
    with pytest.raises(ParameterError) as caught:
        Simulator(context=ros_context, parameter_overrides=[
            Parameter(name, value=value) for name, value in overrides.items()])
    assert str(caught.value).startswith(message) and '\n' not in str(caught.value)


def test_a_monte_carlo_of_a_physics_run_scales_its_pushes_and_varies_its_wheels(tmp_path):
    from diff_drive_tracking.core.disturbance import ModelUncertainty, Push
    from diff_drive_tracking.studies.montecarlo import Variation, variants
    push = Push(start=1.0, duration=0.5, force_x=4.0, force_y=-2.0, torque=0.1)
    base = replace(load_scenario('burger_circle'), duration=2.0)
    base = replace(base, disturbances=type(base.disturbances)((push,)))
    runs = variants(base, 4, Variation(disturbance_spread=0.5, model_spread=0.02))
    assert runs[0].disturbances.events[0] == push       # run 0: the scenario's magnitudes
    for run in runs[1:]:
        pushed = next(e for e in run.disturbances.events if isinstance(e, Push))
        factor = pushed.force_x / push.force_x
        assert 0.5 <= factor <= 1.5 and factor != 1.0
        assert (pushed.force_y, pushed.torque) == pytest.approx(
            (factor * push.force_y, factor * push.torque))
        wheels = next(e for e in run.disturbances.events if isinstance(e, ModelUncertainty))
        assert wheels.start == 0.0 and 0.98 <= wheels.wheel_radius_scale <= 1.02
        assert simulate(run).metrics.samples == 101     # and the engine runs it


def test_a_coarse_physics_rate_steps_the_engine_at_most_a_millisecond_at_a_time():
    # the simulator's default 200 Hz: 5 ms contacts would be soft (measured before the
    # split, 2.2 / 2.7 mm against 0.5 / 1.6 mm at 1 kHz over 40 s of the shipped circle)
    fine = replace(load_scenario('burger_circle'), duration=20.0)
    coarse = replace(fine, physics_rate=200.0)
    assert SimulatedRobot(coarse.robot_spec()).plant.engine_step == pytest.approx(0.001)
    # every command and sample lies on both grids: five engine steps of a 200 Hz step are
    # the five steps at 1 kHz, and the runs are one
    a, b = simulate(fine), simulate(coarse)
    for x, y in zip(a.log, b.log):
        assert np.array_equal(x, y)
