"""Scenario files: the shipped ones load, and every kind of mistake gives one clear line."""

from diff_drive_tracking.boundary.scenario_file import load_scenario, SCENARIO_DIR
from diff_drive_tracking.cli import main
from diff_drive_tracking.core.disturbance import ModelUncertainty, VelocityDisturbance
from diff_drive_tracking.core.laws import Law
from diff_drive_tracking.core.scenario import scenario_from_dict, ScenarioError
import pytest

MINIMAL = """\
name: minimal
trajectory: {type: circle, radius: 1.0, period: 20.0}
duration: 10.0
control_rate: 50.0
"""

FULL = """\
name: full
trajectory: {type: figure_eight, amplitude_x: 1.0, amplitude_y: 0.5, period: 30.0}
duration: 30.0
control_rate: 50.0
physics_rate: 200.0
initial: {x: 0.1, y: 0.0, theta: 0.5, speed: 0.0}
controller:
  law: fb
  gains: {k1: 4.0, k2: 4.0, k3: 4.0, k4: 4.0}
  min_speed: 0.05
  max_linear_speed: 1.0
  max_angular_speed: 3.0
  max_linear_acceleration: 2.0
robot: {wheel_radius: 0.05, track_width: 0.3, max_wheel_speed: 20.0}
disturbances:
  - {type: velocity, start: 5.0, duration: 0.5, linear: 0.1, angular: 0.0}
  - {type: pose_kick, time: 10.0, x: 0.05}
  - {type: model_uncertainty, start: 20.0, wheel_radius_scale: 0.98}
noise: {position_std: 0.001, heading_std: 0.001, linear_speed_std: 0.0}
seed: 3
"""


def write(tmp_path, text, name='case.yaml'):
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


@pytest.mark.parametrize('path', sorted(SCENARIO_DIR.glob('*.yaml')), ids=lambda p: p.name)
def test_shipped_scenarios_load(path):
    assert load_scenario(path).name == path.stem


def test_minimal_scenario_fills_defaults(tmp_path):
    scenario = load_scenario(write(tmp_path, MINIMAL))
    assert scenario.controller.law is Law.FF_FB
    assert scenario.physics_rate == 50.0 and scenario.substeps == 1
    assert scenario.disturbances.events == ()
    start = scenario.trajectory.sample(0.0)
    assert scenario.initial_pose() == (start.x, start.y, start.heading)


def test_every_section_is_read(tmp_path):
    scenario = load_scenario(write(tmp_path, FULL))
    assert scenario.controller.law is Law.FB and scenario.controller.gains.k1 == 4.0
    assert scenario.initial_speed() == 0.0 and scenario.substeps == 4
    kinds = [type(e) for e in scenario.disturbances.events]
    assert VelocityDisturbance in kinds and ModelUncertainty in kinds
    assert scenario.robot.track_width == 0.3 and scenario.seed == 3


def test_poles_give_gains(tmp_path):
    text = MINIMAL + ('controller: {poles: {natural_frequency_x: 3.0, damping_x: 1.0, '
                      'natural_frequency_y: 2.0, damping_y: 0.5}}\n')
    gains = load_scenario(write(tmp_path, text)).controller.gains
    assert (gains.k1, gains.k2, gains.k3, gains.k4) == (9.0, 6.0, 4.0, 2.0)


def test_lqr_weights_give_gains(tmp_path):
    text = MINIMAL + ('controller: {lqr: {q_position_x: 16.0, q_velocity_x: 1.0, r_x: 1.0, '
                      'q_position_y: 4.0, q_velocity_y: 0.0, r_y: 4.0}}\n')
    gains = load_scenario(write(tmp_path, text)).controller.gains
    assert (gains.k1, gains.k2, gains.k3) == (4.0, 3.0, 1.0)
    assert gains.k4 == pytest.approx(2.0 ** 0.5)


BAD = [
    ('unknown top key', MINIMAL + 'speed: 3\n',
     "scenario 'case.yaml': speed is not a known key (allowed here: name, description,"),
    ('unknown nested key', MINIMAL.replace('radius: 1.0', 'radius: 1.0, size: 2'),
     "scenario 'case.yaml': trajectory.size is not a known key (allowed here: radius,"),
    ('wrong type', MINIMAL.replace('duration: 10.0', 'duration: ten'),
     "scenario 'case.yaml': duration must be a number, got 'ten'"),
    ('bool is not a number', MINIMAL.replace('radius: 1.0', 'radius: true'),
     "scenario 'case.yaml': trajectory.radius must be a number, got True"),
    ('out of range', MINIMAL.replace('radius: 1.0', 'radius: -1.0'),
     "scenario 'case.yaml': trajectory.radius must be > 0 m, got -1.0"),
    ('missing field', MINIMAL.replace('duration: 10.0\n', ''),
     "scenario 'case.yaml': duration is required"),
    ('missing nested field', MINIMAL + 'disturbances: [{type: velocity, start: 1.0}]\n',
     "scenario 'case.yaml': disturbances[0].duration is required"),
    ('negative start', MINIMAL + ('disturbances:\n  - {type: velocity, start: 1, duration: 1}\n'
                                  '  - {type: velocity, start: -2.0, duration: 1}\n'),
     "scenario 'case.yaml': disturbances[1].start must be >= 0 s, got -2.0"),
    ('unknown trajectory', MINIMAL.replace('type: circle', 'type: spiral'),
     "scenario 'case.yaml': trajectory.type must be one of circle, figure_eight, line, "
     "identification, waypoints, path_file, got 'spiral'"),
    ('unknown law', MINIMAL + 'controller: {law: pid}\n',
     "scenario 'case.yaml': controller.law must be one of ff, fb, ff_fb, kanayama, "
     "pure_pursuit, mpc, rpp, got 'pid'"),
    ('gains and poles', MINIMAL + ('controller: {gains: {k1: 1, k2: 1, k3: 1, k4: 1}, '
                                   'poles: {natural_frequency_x: 1}}\n'),
     "scenario 'case.yaml': controller gives more than one of gains, poles and lqr; give "
     'one of them'),
    ('bad lqr weights', MINIMAL + ('controller: {lqr: {q_position_x: 0, q_velocity_x: 0, '
                                   'r_x: 1, q_position_y: 1, q_velocity_y: 0, r_y: 1}}\n'),
     "scenario 'case.yaml': controller.lqr give no gains: LQR weights of x must be "
     'q_position > 0, q_velocity >= 0, r > 0, got 0.0, 0.0, 1.0'),
    ('unstable gains', MINIMAL + 'controller: {gains: {k1: 1, k2: 0, k3: 1, k4: 1}}\n',
     "scenario 'case.yaml': controller.gains.k2 must be > 0 for a stable closed loop, got 0.0"),
    ('physics rate', MINIMAL + 'physics_rate: 75.0\n',
     "scenario 'case.yaml': physics_rate must be an integer multiple of control_rate"),
    ('not a mapping', '- just\n- a list\n',
     "scenario 'case.yaml': must be a mapping, got list"),
    ('empty file', '',
     "scenario 'case.yaml': must be a mapping, got NoneType"),
    ('yaml syntax', MINIMAL + 'noise: {position_std: [1\n',
     "scenario 'case.yaml': YAML syntax error at line"),
    ('nan value', MINIMAL.replace('duration: 10.0', 'duration: .nan'),
     "scenario 'case.yaml': duration must be a finite number, got nan"),
    ('bytes that are not UTF-8', b'name: \xff\xfe\n', "scenario 'case.yaml': cannot be read"),
    ('a trajectory type that is a list', MINIMAL.replace('type: circle', 'type: [circle]'),
     "scenario 'case.yaml': trajectory.type must be one of circle"),
    ('a waypoint x of null', MINIMAL.replace(
        '{type: circle, radius: 1.0, period: 20.0}',
        '{type: waypoints, points: [{x: 0, y: 0}, {x: null, y: 1}]}'),
     "scenario 'case.yaml': trajectory.points[1].x must be a number, got None"),
    ('an untimed path 1000 km long', MINIMAL.replace(
        '{type: circle, radius: 1.0, period: 20.0}',
        '{type: waypoints, points: [{x: 0, y: 0}, {x: 1.0e+6, y: 0}]}'),
     "scenario 'case.yaml': trajectory points the path is 1e+03 km long; a time law "
     'samples it every 0.02 m, so at most 10 km'),
    ('a key given twice', MINIMAL + 'duration: 3.0\n',
     "scenario 'case.yaml': YAML syntax error at line 5: key 'duration' is given twice"),
    ('duration read as a string (1.0e12)', MINIMAL.replace('duration: 10.0', 'duration: 1.0e12'),
     "scenario 'case.yaml': duration must be a number, got '1.0e12' (a string: quoted, or an "
     'exponent without a sign, which YAML reads as text; write 1.0e+12, not 1.0e12)'),
    ('duration 1e12 s', MINIMAL.replace('duration: 10.0', 'duration: 1.0e+12'),
     "scenario 'case.yaml': duration must be within +-1e+06, got 1000000000000.0"),
    ('duration x rate beyond the step bound', MINIMAL.replace('duration: 10.0',
                                                              'duration: 1.0e+6'),
     "scenario 'case.yaml': duration x physics_rate gives 5e+07 plant steps, more than the "
     '1e+07 a run may take'),
    ('control_rate 1e9 Hz', MINIMAL.replace('control_rate: 50.0', 'control_rate: 1.0e+9'),
     "scenario 'case.yaml': control_rate must be within +-1e+06, got 1000000000.0"),
    ('control_rate above the node limit', MINIMAL.replace('control_rate: 50.0',
                                                          'control_rate: 2000.0'),
     "scenario 'case.yaml': control_rate must be <= 1000 Hz (the controller node's limit)"),
    ('initial.x .inf', MINIMAL + 'initial: {x: .inf}\n',
     "scenario 'case.yaml': initial.x must be a finite number, got inf (.inf is allowed only "
     'for max_wheel_speed, max_wheel_acceleration, end)'),
    ('robot.track_width .inf', MINIMAL + 'robot: {track_width: .inf}\n',
     "scenario 'case.yaml': robot.track_width must be a finite number, got inf"),
    ('radius 1e300', MINIMAL.replace('radius: 1.0', 'radius: 1.0e+300'),
     "scenario 'case.yaml': trajectory.radius must be within +-1e+06, got 1e+300"),
    ('seed beyond int64', MINIMAL + 'seed: 100000000000000000000000\n',
     "scenario 'case.yaml': seed must be within +-9.22337e+18"),
    ('negative seed', MINIMAL + 'seed: -1\n', "scenario 'case.yaml': seed must be >= 0, got -1"),
    ('disturbances not a list', MINIMAL + 'disturbances: {type: velocity}\n',
     "scenario 'case.yaml': disturbances must be a list, got dict"),
    ('waypoints timed and untimed mixed', MINIMAL.replace(
        '{type: circle, radius: 1.0, period: 20.0}',
        '{type: waypoints, points: [{x: 0, y: 0, t: 0}, {x: 1, y: 0}]}'),
     "scenario 'case.yaml': trajectory.points[1].t must be given on every point or on none"),
    ('path_file CSV missing', MINIMAL.replace('{type: circle, radius: 1.0, period: 20.0}',
                                              '{type: path_file, file: none.csv}'),
     "scenario 'case.yaml': trajectory.file 'none.csv': cannot be read"),
    ('physics mass negative', MINIMAL + 'physics: {engine: mujoco, mass: -1}\n',
     "scenario 'case.yaml': physics.mass must be in [0, 1000] kg, got -1.0"),
    ('physics model file missing', MINIMAL + 'physics: {engine: mujoco, model: /no/base.xml}\n',
     "scenario 'case.yaml': physics.model is no file: '/no/base.xml'"),
    ('physics engine unknown', MINIMAL + 'physics: {engine: warp}\n',
     "scenario 'case.yaml': physics.engine must be one of kinematic, mujoco, got 'warp'"),
    ('physics slope nan', MINIMAL + 'physics: {engine: mujoco, slope: .nan}\n',
     "scenario 'case.yaml': physics.slope must be a finite number, got nan"),
    ('velocity disturbance on the physics engine', MINIMAL + (
        'physics: {engine: mujoco}\n'
        'disturbances: [{type: velocity, start: 1, duration: 1, linear: 0.1}]\n'),
     "scenario 'case.yaml': disturbances[0].type velocity is not for the physics engine"),
    ('push on the kinematic engine', MINIMAL + (
        'disturbances: [{type: push, start: 1, duration: 1, force_x: 5}]\n'),
     "scenario 'case.yaml': disturbances[0].type push is a force, which needs the physics "
     'engine'),
]


@pytest.mark.parametrize('text, message', [case[1:] for case in BAD],
                         ids=[case[0] for case in BAD])
def test_malformed_scenario_gives_one_line_naming_file_and_key(tmp_path, capsys, text,
                                                               message):
    """Through `ddt simulate`: exit status 2 and one line on stderr, no traceback."""
    assert main(['simulate', str(write(tmp_path, text))]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith('ddt: error: ' + message) and captured.out == ''
    assert captured.err.count('\n') == 1


def test_missing_file_is_a_clear_error():
    with pytest.raises(ScenarioError, match="scenario 'no_such_scenario': no such file"):
        load_scenario('no_such_scenario')


def test_cli_reports_a_bad_scenario_in_one_line_without_traceback(tmp_path, capsys):
    path = write(tmp_path, MINIMAL.replace('duration: 10.0', 'duration: -1'))
    assert main(['simulate', str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.err == "ddt: error: scenario 'case.yaml': duration must be > 0 s, got -1.0\n"
    assert captured.out == ''


def leaf_paths(data, prefix=()):
    """Yield the key path of every leaf value of a nested mapping or list."""
    if isinstance(data, dict):
        for key, value in data.items():
            yield from leaf_paths(value, prefix + (key,))
    elif isinstance(data, list):
        for index, value in enumerate(data):
            yield from leaf_paths(value, prefix + (index,))
    else:
        yield prefix


MUTATIONS = (0, -1, 1e6, float('inf'), float('nan'), 'x', [], {}, None, True, 10 ** 7)


@pytest.mark.parametrize('path', sorted(SCENARIO_DIR.glob('*.yaml')), ids=lambda p: p.name)
def test_every_value_of_a_shipped_scenario_made_wrong_loads_or_is_one_error(path):
    """Each leaf of each shipped scenario set to each bad value: a scenario or ScenarioError."""
    import copy
    import yaml
    base = yaml.safe_load(path.read_text())
    for keys in leaf_paths(base):
        for value in MUTATIONS:
            data = copy.deepcopy(base)
            target = data
            for key in keys[:-1]:
                target = target[key]
            target[keys[-1]] = value
            try:
                scenario_from_dict(data, source=path.name)
            except ScenarioError:
                pass
