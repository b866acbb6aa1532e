"""
``ddt identify``: a recorded identification run gives back the base it ran on.

A lockstep run of the trajectory publisher's ``identification`` reference through the
nodes, recorded by the recorder node, on a base with a lag and a dead time the controller
is not told of; then the bag, the table, the parameter file, the figure and the JSON, and
the bags that hold no run to identify.
"""

import json

from diff_drive_tracking.bags import bag
from diff_drive_tracking.bags.identification import identify_bag
from diff_drive_tracking.studies.harness import run_in_process
import pytest
from test_faults import ddt, one_line, run_bag
import yaml

pytestmark = pytest.mark.ros
TAU, DEAD = 0.12, 0.06       # [s] the base's lag and dead time
DEAD_TIME_TOLERANCE = 0.005  # [s]
TIME_CONSTANT_TOLERANCE = 0.10


def scenario(directory, tau=TAU, dead=DEAD):
    """Write the identification run on a base of lag ``tau`` and dead time ``dead`` [s]."""
    document = {
        'name': 'identify_base', 'duration': 33.0, 'control_rate': 50.0,
        'physics_rate': 1000.0, 'initial': {'speed': 0.0},
        'trajectory': {'type': 'identification', 'square': 2.0, 'max_speed': 0.22},
        'controller': {'law': 'ff_fb', 'max_linear_speed': 0.22, 'max_angular_speed': 2.84,
                       'max_linear_acceleration': 1.0},
        'robot': {'wheel_radius': 0.033, 'track_width': 0.16, 'max_wheel_speed': 12.0},
        'actuators': {'time_constant': tau, 'dead_time': dead},
        'disturbances': [{'type': 'model_uncertainty', 'start': 0.0,
                          'wheel_radius_scale': 0.96, 'track_width_scale': 1.0}],
        'odometry': {'pose': 'encoders', 'twist': 'encoders', 'encoder_resolution': 4096},
        'noise': {'position_std': 0.001, 'heading_std': 0.001}, 'seed': 5}
    path = directory / f'identify_{tau:g}_{dead:g}.yaml'
    path.write_text(yaml.safe_dump(document))
    return path


@pytest.fixture(scope='module')
def recorded(tmp_path_factory):
    directory = tmp_path_factory.mktemp('identify')
    run_in_process(scenario(directory), bag_path=directory / 'bag', timeout=300.0)
    return directory / 'bag'


def test_an_identification_run_gives_back_the_dead_time_lag_and_wheel_scale(recorded):
    run = identify_bag(recorded)
    assert run.truth_source == '/ground_truth'
    for fit in run.result.fits:
        assert fit.excited, fit.reason
        assert abs(fit.dead_time - DEAD) < DEAD_TIME_TOLERANCE, fit
        assert abs(fit.time_constant - TAU) < TIME_CONSTANT_TOLERANCE * TAU, fit
        # the encoders count the wheels: they report what the wheels were told
        assert fit.gain == pytest.approx(1.0, abs=0.01), fit
    linear, angular = run.result.scales
    # wheels 4 % small, the encoders' nominal radius: the ground moves 0.96x the report
    assert linear.scale == pytest.approx(0.96, abs=0.003)
    assert angular.scale == pytest.approx(0.96, abs=0.003)
    peak_speed, peak_rate = (top.speed for top in run.result.reached)
    assert 0.1 < peak_speed <= 0.22 * 1.05 and 0.5 < peak_rate <= 2.84 * 1.05


def test_ddt_identify_prints_writes_the_controller_file_and_draws(recorded, tmp_path, capsys):
    from diff_drive_tracking.cli import main
    written = tmp_path / 'base.yaml'
    assert main(['identify', str(recorded), '--write', str(written), '--plots',
                 str(tmp_path / 'figures')]) == 0
    out = capsys.readouterr().out
    assert 'linear' in out and 'angular' in out and 'not excited' not in out
    parameters = yaml.safe_load(written.read_text())['/**/controller']['ros__parameters']
    assert parameters['latency_compensation'] is True
    assert abs(parameters['actuator_dead_time'] - DEAD) < DEAD_TIME_TOLERANCE
    assert abs(parameters['actuator_time_constant'] - TAU) < TIME_CONSTANT_TOLERANCE * TAU
    assert (tmp_path / 'figures' / 'identification.png').stat().st_size > 10_000
    assert main(['identify', str(recorded), '--json']) == 0
    report = json.loads(capsys.readouterr().out)
    assert report['controller'] == parameters
    assert set(report['axes']) == {'linear', 'angular'}
    assert report['axes']['linear']['dead_time_std'] > 0.0


def test_a_bag_without_commands_is_one_line_naming_what_is_missing(tmp_path, capsys):
    one_line(*ddt(['identify', str(run_bag(tmp_path / 'run', count=100))], capsys),
             'no cmd_vel messages; identification needs the commands (cmd_vel) and the '
             'odometry (odom)')


def test_a_bag_that_does_not_exist_or_is_damaged_is_one_line(tmp_path, capsys):
    one_line(*ddt(['identify', str(tmp_path / 'nothing')], capsys), 'nothing')
    path = run_bag(tmp_path / 'run', count=100)
    mcap = next(path.glob('*.mcap'))
    mcap.write_bytes(mcap.read_bytes()[:200])
    status, stderr = ddt(['identify', str(path)], capsys)
    one_line(status, stderr, f"bag '{path}'")


def straight_bag(path, fast, slow):
    """
    Write a run on a line: speed steps between ``slow`` and ``fast``, the yaw rate 0.

    Each command is logged 1 ms after the odometry it answers and moves the base from two
    periods later on, through a discrete lag of about 0.1 s (the fit finds 30 ms and 89 ms:
    the discrete update takes the new speed over the whole period).
    """
    from diff_drive_tracking.boundary import conversions as conv
    from diff_drive_tracking.core.model import Pose2D, Twist2D
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from rclpy.serialization import serialize_message
    with bag.BagWriter(path) as writer:
        writer.add_topic('/cmd_vel', 'geometry_msgs/msg/Twist')
        writer.add_topic('/odom', 'nav_msgs/msg/Odometry')
        x, speed, sent = 0.0, 0.0, [0.0, 0.0]
        for k in range(1000):
            command = Twist2D(fast if (k // 50) % 2 else slow, 0.0)
            sent.append(command.v)
            stamp = k * 20_000_000
            odom = Odometry()
            conv.fill_odometry(odom, stamp_ns=stamp, frame_id='odom', child_frame_id='base_link',
                               pose=Pose2D(x, 0.0, 0.0), twist=Twist2D(speed, 0.0))
            writer.write('/odom', stamp, serialize_message(odom))
            twist = Twist()
            conv.fill_command(twist, command)
            writer.write('/cmd_vel', stamp + 1_000_000, serialize_message(twist))
            # the command of two periods ago, through a lag of about 0.1 s
            speed += (sent[-3] - speed) * 0.2
            x += speed * 0.02
    return path


def test_a_run_that_never_turns_says_so_and_writes_what_the_speed_gives(tmp_path, capsys):
    from diff_drive_tracking.cli import main
    path = straight_bag(tmp_path / 'straight', 0.2, 0.05)
    written = tmp_path / 'base.yaml'
    assert main(['identify', str(path), '--write', str(written)]) == 0
    text = capsys.readouterr().out
    assert 'angular    not excited enough to fit: the command spans 0 rad/s only' in text
    parameters = yaml.safe_load(written.read_text())['/**/controller']['ros__parameters']
    run = identify_bag(path)
    assert parameters['actuator_dead_time'] == round(run.result.fits[0].dead_time, 4)
    assert parameters['actuator_dead_time'] == pytest.approx(0.030, abs=0.003)


def test_a_run_that_excites_neither_axis_writes_no_file_and_says_why(tmp_path, capsys):
    path = straight_bag(tmp_path / 'constant', 0.1, 0.1)
    written = tmp_path / 'base.yaml'
    one_line(*ddt(['identify', str(path), '--write', str(written)], capsys),
             'neither axis was excited enough to fit: linear: the command spans 0 m/s only')
    assert not written.exists()
