"""
The fault matrix: what each fault a hostile but realistic deployment produces must lead to.

:data:`MATRIX` is the table (category, fault, outcome, the test that holds it);
``docs/faults.md`` shows the same table, and :func:`test_the_fault_document_shows_the_matrix`
keeps the two equal. Most rows are tests of this module; rows held by a test elsewhere name
it, and :func:`test_every_row_is_held_by_a_test_that_exists` checks it is there.

The outcomes:

- ``zero``: the controller commands zero velocity within one input timeout of the fault
  (or ramps to rest at its deceleration limit, where that is the documented answer), with
  the status that says why;
- ``exit 2``: one line on stderr naming what is wrong, exit status 2, no traceback;
- ``exit 1``: a run that cannot go on ends with one error line naming why, exit status 1;
- ``refused``: a run-time parameter change is refused with the reason, the old value kept;
- ``kept``: a finalized bag keeps every message; damaged bytes are never read, replayed or
  recovered as data;
- ``applied``: the values given are the ones in force (none silently dropped);
- ``logged``: a warning, at most one a second, says what happened and how often;
- ``bounded``: no callback fails, and every command sent is finite and within the limits
  in force (the fuzzed inputs).
"""

import importlib
import json
import math
from pathlib import Path
import random
import re
import subprocess
import sys
import time

from diff_drive_tracking.bags import bag
from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.core.estimation import EstimatorConfig
from diff_drive_tracking.core.laws import ControllerConfig, Law, MeasuredState
from diff_drive_tracking.core.model import Pose2D
from diff_drive_tracking.core.supervision import input_status, Overruns, Status
from diff_drive_tracking.core.tracker import Odometry, Tracker
from diff_drive_tracking.core.trajectories import Circle
from geometry_msgs.msg import AccelStamped
from nav_msgs.msg import Odometry as OdometryMsg
import pytest
from rclpy.serialization import serialize_message
from test_follow_path import drive, plan_message
from test_follow_path import path_rig  # noqa: F401 (a fixture the plan tests share)
from test_fuzz import EXAMPLES
from test_scenario_file import BAD

pytestmark = pytest.mark.ros   # the module imports the ROS stack

TEST_DIR = Path(__file__).resolve().parent
FAULTS_DOC = TEST_DIR.parent / 'docs' / 'faults.md'
BIN = Path(sys.executable).parent
CIRCLE = Circle(radius=1.0, period=20.0)
TIMEOUT = 0.5        # [s] the controller's default input timeout
PERIOD = 0.02        # [s] its default control period
ODOMETRY = 'nav_msgs/msg/Odometry'

ZERO, EXIT_1, EXIT_2, REFUSED, KEPT = 'zero', 'exit 1', 'exit 2', 'refused', 'kept'
APPLIED, LOGGED, BOUNDED = 'applied', 'logged', 'bounded'

# --- the matrix --------------------------------------------------------------------------

MATRIX = [('scenario file', fault, EXIT_2, 'test_scenario_file.py::'
           f'test_malformed_scenario_gives_one_line_naming_file_and_key[{fault}]')
          for fault, _, _ in BAD] + [
    ('scenario file', 'every value of every shipped scenario set to each of 11 bad ones',
     EXIT_2, 'test_scenario_file.py::'
     'test_every_value_of_a_shipped_scenario_made_wrong_loads_or_is_one_error'),
    ('scenario file', 'a run that diverges (errors infinite or NaN)', EXIT_2,
     'test_faults.py::test_a_run_that_diverges_is_no_result'),
    ('scenario file', 'a scenario that does not exist', EXIT_2,
     'test_scenario_file.py::test_cli_reports_a_bad_scenario_in_one_line_without_traceback'),
    ('command line', '`ddt experiment --jobs 0`', EXIT_2,
     'test_faults.py::test_a_count_below_one_is_refused'),
    ('command line', '`ddt calibrate --top 0`', EXIT_2,
     'test_faults.py::test_a_count_below_one_is_refused'),
    ('command line', '`ddt analyze --plots` into a directory that cannot be made', EXIT_2,
     'test_faults.py::test_plots_into_a_place_that_cannot_hold_them'),
    ('command line', '`ddt analyze` of a bag that does not exist', EXIT_2,
     'test_bag_file.py::test_bag_commands_refuse_bad_input_in_one_line'),
    ('command line', '`ddt replay` of a bag that does not exist', EXIT_2,
     'test_recorder.py::test_ddt_replay_of_a_missing_bag_says_so_in_one_line'),
    ('parameters at start', 'a misspelt name (`-p max_linear_sped:=0.1`)', EXIT_2,
     'test_faults.py::test_a_misspelt_parameter_names_the_closest_one'),
    ('parameters at start', '`--params-file` that does not exist', EXIT_2,
     'test_faults.py::test_a_bad_params_file_is_one_line_and_exit_2[missing]'),
    ('parameters at start', '`--params-file` with a YAML syntax error', EXIT_2,
     'test_faults.py::test_a_bad_params_file_is_one_line_and_exit_2[syntax]'),
    ('parameters at start', 'a value out of range, of the wrong type or not a choice', EXIT_2,
     'test_processes.py::test_invalid_parameter_exits_with_one_line_and_no_traceback'),
    ('parameters at start', 'a law, gain or timeout that is refused (in-process)', EXIT_2,
     'test_nodes.py::test_invalid_parameters_are_refused_at_start_up'),
    ('parameters at start', 'a simulator physics it cannot build: no such MJCF file, an '
     "unknown model, a shipped model's setting on a file (in-process)", EXIT_2,
     'test_physics.py::test_the_simulator_node_refuses_a_physics_it_cannot_build_at_start_up'),
    ('parameters at start', "an MJCF file without the named wheels' joints or servos, or "
     'that does not parse', EXIT_2,
     'test_physics.py::test_a_model_file_without_its_parts_is_refused_naming_the_part'),
    ('parameters at start', 'shipped parameter files under a namespace (`-r __ns:=/robot1`)',
     APPLIED, 'test_parameter_files.py::test_parameter_file_is_what_the_node_runs_with'),
    ('parameters at start', 'every parameter of the three nodes at a bad value (tiny, huge, '
     'inf, nan, long or invalid names) that its declared type, range or choices exclude',
     EXIT_2,
     'test_faults.py::test_every_parameter_at_a_bad_value_is_refused_as_its_descriptor_says'),
    ('parameters at run time', 'a gain out of range, an unknown law, a read-only rate',
     REFUSED, 'test_nodes.py::'
     'test_run_time_parameter_changes_are_validated_and_refused_ones_keep_the_old_value'),
    ('parameters at run time', 'a name the node does not have', REFUSED,
     'test_faults.py::test_an_unknown_parameter_at_run_time_is_refused'),
    ('odometry', 'none yet', ZERO,
     'test_nodes.py::test_controller_commands_zero_until_it_has_odometry'),
    ('odometry', 'it stops (stale)', ZERO,
     'test_nodes.py::test_controller_tracks_then_stops_when_odometry_goes_stale'),
    ('odometry', 'NaN in the pose', ZERO,
     'test_nodes.py::test_controller_ignores_nan_odometry_and_stays_safe'),
    ('odometry', 'one message stamped 30 s ahead, then silence', ZERO,
     'test_faults.py::test_one_odometry_stamped_30_s_ahead_then_silence_stops_the_robot'),
    ('odometry', 'pose (1e308, 1e308): the law overflows', ZERO,
     'test_faults.py::test_an_overflowing_state_gives_a_zero_command_and_a_status'),
    ('odometry', 'an all-zero or non-unit quaternion', ZERO,
     'test_faults.py::test_an_orientation_that_is_no_rotation_is_refused'),
    ('odometry', 'in frame map, the reference in odom', ZERO,
     'test_faults.py::test_a_pose_in_another_frame_than_the_reference_stops_the_robot'),
    ('odometry', 'stamped before the trajectory starts', ZERO,
     'test_nodes.py::test_controller_holds_still_before_the_path_starts'),
    ('clock', '/clock jumps back with odometry stopping', ZERO,
     'test_faults.py::test_a_clock_that_jumps_back_clears_the_inputs_and_stops'),
    ('clock', 'use_sim_time but no /clock ever', LOGGED,
     'test_faults.py::test_sim_time_without_a_clock_is_said'),
    ('clock', 'the robot clock ahead of the controller by more than the timeout', ZERO,
     'test_faults.py::test_odometry_stamped_far_in_the_future_is_not_fresh'),
    ('reference', 'a stream without its Path', ZERO,
     'test_faults.py::test_a_reference_stream_without_its_path_holds_zero'),
    ('reference', 'an empty Path mid-run', ZERO,
     'test_faults.py::test_an_empty_path_mid_run_ramps_to_rest'),
    ('reference', 'the end of the Path passes', ZERO,
     'test_nodes.py::test_controller_ramps_to_rest_after_the_path_ends'),
    ('plan', 'an empty plan mid-run (cancel)', ZERO,
     'test_follow_path.py::test_an_empty_plan_ramps_to_rest_sends_one_zero_and_then_goes_quiet'),
    ('plan', 'NaN in a pose of the plan', ZERO,
     'test_faults.py::test_a_plan_with_nan_is_ignored_and_the_robot_stays_still'),
    ('plan', 'a plan in map, odometry in odom', ZERO,
     'test_faults.py::test_a_plan_in_another_frame_than_the_odometry_is_not_followed'),
    ('velocity command', 'NaN, Inf or 1e308 m/s on cmd_vel to the simulator', ZERO,
     'test_faults.py::test_a_command_beyond_any_base_is_refused'),
    ('localization', 'none yet (pose_source localization)', ZERO,
     'test_faults.py::test_localization_that_stops_stops_the_robot_after_max_dead_reckoning'),
    ('localization', 'it stops while the robot drives', ZERO,
     'test_faults.py::test_localization_that_stops_stops_the_robot_after_max_dead_reckoning'),
    ('process signals', 'SIGINT, SIGTERM or SIGHUP to the controller', ZERO,
     'test_processes.py::test_controller_sends_a_final_zero_on_shutdown'),
    ('process signals', 'SIGINT or SIGTERM to the recorder at 1 kHz', KEPT,
     'test_recorder.py::test_a_signal_closes_a_complete_bag_holding_every_message_at_1khz'),
    ('recorder', 'SIGKILL: no metadata.yaml, no footer', KEPT,
     'test_recorder.py::test_after_sigkill_ddt_recovers_every_flushed_message'),
    ('recorder', 'the output bag exists already', EXIT_2,
     'test_recorder.py::test_an_existing_output_is_refused_in_one_line'),
    ('recorder', 'a topic name rcl cannot expand (`topics: [bad name]`)', EXIT_2,
     'test_faults.py::test_a_topic_name_that_is_no_name_is_one_line'),
    ('recorder', 'a write error (disk full)', KEPT,
     'test_recorder.py::test_a_write_error_stops_recording_without_a_crash'),
    ('recorder', 'a stop while received messages wait to be written', KEPT,
     'test_recorder.py::test_a_stop_while_messages_wait_writes_them_before_the_bag_closes'),
    ('recorder', 'starved of CPU beyond what its publishers can send again', LOGGED,
     'test_recorder.py::test_a_starved_recorder_counts_says_and_keeps_what_was_lost'),
    ('bags', 'a bag whose recorder lost messages: `ddt analyze`', LOGGED,
     'test_faults.py::test_a_bag_the_recorder_lost_messages_of_says_so_in_its_analysis'),
    ('bags', '4 KB of random bytes inside a chunk: `ddt analyze`', KEPT,
     'test_faults.py::test_a_damaged_chunk_is_never_read_replayed_or_recovered_as_data'),
    ('bags', '4 KB of random bytes inside a chunk: `ddt replay`', EXIT_2,
     'test_faults.py::test_a_damaged_bag_is_not_replayed'),
    ('bags', '4 KB of random bytes inside a chunk: `ddt recover`', KEPT,
     'test_faults.py::test_a_damaged_chunk_is_never_read_replayed_or_recovered_as_data'),
    ('bags', '/odom of another type (std_msgs/String)', EXIT_2,
     'test_faults.py::test_a_topic_of_the_wrong_type_is_named'),
    ('bags', 'bytes that do not decode as the topic type', EXIT_2,
     'test_faults.py::test_undecodable_bytes_are_named_by_topic'),
    ('bags', 'a bag that was never closed', EXIT_2,
     'test_bag_file.py::test_an_unclosed_bag_says_how_to_recover_it'),
    ('bags', 'a bag cut off at any byte', KEPT,
     'test_bag_file.py::test_recovery_keeps_every_flushed_message_of_a_cut_off_file'),
    ('bags', '`ddt identify` of a bag without commands', EXIT_2,
     'test_identify_bag.py::test_a_bag_without_commands_is_one_line_naming_what_is_missing'),
    ('bags', '`ddt identify` of a bag that does not exist, or is cut off', EXIT_2,
     'test_identify_bag.py::test_a_bag_that_does_not_exist_or_is_damaged_is_one_line'),
    ('bags', '`ddt identify --write` of a run that excites neither axis', EXIT_2,
     'test_identify_bag.py::test_a_run_that_excites_neither_axis_writes_no_file_and_says_why'),
    ('simulator', 'a lockstep run that nobody answers', EXIT_1,
     'test_simulator_node_timing.py::'
     'test_a_lockstep_run_that_nobody_answers_ends_with_a_clear_error'),
    ('simulator', 'a run through the harness that makes no progress', EXIT_1,
     'test_simulator_node_timing.py::'
     'test_a_harness_run_without_progress_or_with_a_node_that_gave_up_raises_run_stalled'),
    ('load', 'the control timer misses periods (1 kHz)', LOGGED,
     'test_faults.py::test_missed_control_periods_are_counted_and_reported'),
    ('parameters at run time', '`max_linear_speed` set while the speed comes from the '
     'estimate (the filter was rebuilt empty: IndexError)', APPLIED,
     'test_reconfigure.py::test_the_reported_crash_max_linear_speed_with_the_speed_estimate'),
    ('parameters at run time', 'every change of the configuration between two cycles of the '
     'core (limits, gains, law, speed source, estimator noise)', APPLIED,
     'test_reconfigure.py::'
     'test_a_change_between_two_cycles_leaves_a_tracker_the_next_cycle_can_use'),
    ('parameters at run time', 'every run-time parameter at a valid value while tracking, in '
     '8 modes', APPLIED, 'test_runtime_parameters.py::'
     'test_every_run_time_parameter_set_while_tracking_is_refused_or_in_force'),
    ('parameters at run time', 'every run-time parameter at an invalid value while tracking, '
     'in 8 modes', REFUSED, 'test_runtime_parameters.py::'
     'test_every_run_time_parameter_set_while_tracking_is_refused_or_in_force'),
    ('internal error', 'an exception escapes a callback of the controller', ZERO,
     'test_faults.py::test_a_fault_in_a_callback_stops_the_robot_and_the_node'),
    ('internal error', 'the same in the controller process (one error line, exit status 1)',
     ZERO, 'test_processes.py::test_a_fault_in_a_callback_sends_a_zero_logs_one_line_and_exits_1'),
    ('clock', '/clock before 1970 (negative seconds; rclpy cannot take it)', LOGGED,
     'test_fuzz.py::test_the_node_takes_any_clock'),
] + [
    ('fuzzed input', f'{what} ({EXAMPLES[key]} examples)', BOUNDED, f'test_fuzz.py::{test}')
    for what, key, test in (
        ('Odometry of any values, to the core', 'core: odometry messages',
         'test_any_odometry_message_is_refused_or_tracked_within_the_limits'),
        ('any pose, speed and stamp, to the tracker', 'core: tracker states',
         'test_the_tracker_takes_any_state_and_commands_within_the_limits'),
        ('any plan, to the plan follower', 'core: plans',
         'test_any_plan_is_refused_or_followed_within_the_limits'),
        ('Odometry, to the node', 'node: odometry',
         'test_the_node_takes_any_odometry'),
        ('the reference stream, to the node', 'node: reference stream',
         'test_the_node_takes_any_reference_stream'),
        ('the reference Path, to the node', 'node: reference path',
         'test_the_node_takes_any_reference_path'),
        ('a plan, to the node', 'node: plan',
         'test_the_node_takes_any_plan'),
        ('PoseWithCovarianceStamped, to the node', 'node: localization',
         'test_the_node_takes_any_localization'),
        ('/clock, to the node', 'node: /clock',
         'test_the_node_takes_any_clock'),
        ('random and damaged bytes on the raw subscriptions', 'node: raw bytes',
         'test_the_node_takes_any_bytes_on_its_raw_subscriptions'),
    )
]


def held_by(row):
    """Return (module, function, parameter id or None) of a row's test."""
    match = re.fullmatch(r'(\w+)\.py::(\w+)(?:\[(.*)\])?', row[3])
    assert match, row
    return match.groups()


def test_every_row_is_held_by_a_test_that_exists():
    assert len(MATRIX) >= 50
    for row in MATRIX:
        module, function, _ = held_by(row)
        assert callable(getattr(importlib.import_module(module), function, None)), row
        assert row[2] in (ZERO, EXIT_1, EXIT_2, REFUSED, KEPT, APPLIED, LOGGED, BOUNDED), row


def matrix_table():
    """Return the matrix as docs/faults.md's Markdown table."""
    lines = ['| category | fault | outcome | test |', '|---|---|---|---|']
    for category, fault, outcome, test in MATRIX:
        lines.append(f'| {category} | {fault} | {outcome} | `{test.split("[")[0]}` |')
    return '\n'.join(lines)


def test_the_fault_document_shows_the_matrix():
    assert matrix_table() in FAULTS_DOC.read_text(), \
        'docs/faults.md differs from test_faults.MATRIX; print matrix_table()'


# --- exit 2 --------------------------------------------------------------------------------

def one_line(status, stderr, expected, *, usage=False):
    """Assert exit status 2 and one line naming the fault (argparse adds its usage line)."""
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert 'Traceback' not in stderr
    assert status == 2, stderr
    if usage:
        assert lines[0].startswith('usage:'), stderr
        lines = lines[1:]
    assert len(lines) == 1 and expected in lines[0], stderr


def ddt(argv, capsys):
    from diff_drive_tracking.cli import main
    try:
        status = main(argv)
    except SystemExit as stopped:     # argparse
        status = stopped.code
    return status, capsys.readouterr().err


def test_a_run_that_diverges_is_no_result():
    from diff_drive_tracking.cli import CommandError, diverged
    from diff_drive_tracking.core.metrics import TrackingMetrics
    finite = {'rmse_x': 0.1, 'rmse_y': 0.1, 'rmse_position': 0.1, 'max_position_error': 0.2,
              'rmse_heading': 0.1, 'rmse_along_track': 0.1, 'rmse_cross_track': 0.1,
              'samples': 10, 't_start': 0.0, 't_end': 1.0}
    diverged(TrackingMetrics(**finite))
    with pytest.raises(CommandError, match=r'the run diverged \(rmse_x is inf\)'):
        diverged(TrackingMetrics(**{**finite, 'rmse_x': float('inf')}))
    with pytest.raises(CommandError, match='max_position_error is nan'):
        diverged(TrackingMetrics(**{**finite, 'max_position_error': float('nan')}))


def test_a_count_below_one_is_refused(capsys):
    one_line(*ddt(['experiment', '--jobs', '0'], capsys),
             "argument --jobs: must be an integer >= 1, got '0'", usage=True)
    one_line(*ddt(['calibrate', 'paper_circle', '--top', '0'], capsys),
             "argument --top: must be an integer >= 1, got '0'", usage=True)


@pytest.mark.parametrize('content', [None, 'a: [b\n'], ids=['missing', 'syntax'])
def test_a_bad_params_file_is_one_line_and_exit_2(tmp_path, content):
    path = tmp_path / 'params.yaml'
    if content is not None:
        path.write_text(content)
    run = subprocess.run([str(BIN / 'controller'), '--ros-args', '--params-file', str(path)],
                         capture_output=True, text=True, timeout=60)
    expected = 'No such file or directory' if content is None else 'YAML syntax error'
    one_line(run.returncode, run.stderr, f"controller: error: --params-file '{path}'")
    assert expected in run.stderr


def bad_values(spec):
    """Return the values a parameter sweep tries on one parameter."""
    if isinstance(spec.default, bool):
        return ['x']
    if isinstance(spec.default, float):
        return [1e-12, 1e300, float('inf'), float('nan')]
    if isinstance(spec.default, int):
        return [2 ** 62]
    if isinstance(spec.default, str):
        return ['x' * 300, 'bad name']
    return [['bad name']]


def declared_refusal(spec, value):
    """
    Return whether the constraints that ``spec`` declares (its descriptor) exclude ``value``.

    Written from the declaration alone (type, range, choices), not from the validation code,
    so that the two are held against each other.
    """
    kind = type(spec.default)
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return True
        value = float(value)
        if math.isnan(value):
            return True
    elif kind is tuple:
        return not (isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value))
    elif type(value) is not kind:
        return True
    if spec.minimum is not None and (value < spec.minimum or
                                     (spec.exclusive_minimum and value == spec.minimum)):
        return True
    if spec.maximum is not None and value > spec.maximum:
        return True
    return bool(spec.choices) and value not in spec.choices


@pytest.mark.ros
def test_every_parameter_at_a_bad_value_is_refused_as_its_descriptor_says():
    """Validation (a pure function) refuses exactly what each parameter's declaration excludes."""
    from diff_drive_tracking.core.parameters import SCHEMAS
    from diff_drive_tracking.nodes.parameters import ParameterError, validated
    refused = accepted = 0
    for node in ('controller', 'simulator', 'trajectory_publisher', 'recorder'):
        for spec in SCHEMAS[node]:
            for value in bad_values(spec):
                if declared_refusal(spec, value):
                    with pytest.raises(ParameterError, match=f"^parameter '{spec.name}' ") as e:
                        validated(spec, value)
                    assert '\n' not in str(e.value)
                    refused += 1
                else:
                    assert validated(spec, value) == (tuple(value) if isinstance(value, list)
                                                      else value)
                    accepted += 1
    # both kinds occur: the sweep tries values on either side of the declarations
    assert refused > 100 and accepted > 50, (refused, accepted)


def test_a_misspelt_parameter_names_the_closest_one():
    run = subprocess.run([str(BIN / 'controller'), '--ros-args', '-p',
                          'max_linear_sped:=0.1'], capture_output=True, text=True, timeout=60)
    one_line(run.returncode, run.stderr, "parameter 'max_linear_sped' is not a parameter of "
             "node 'controller'; did you mean 'max_linear_speed'?")


def test_a_topic_name_that_is_no_name_is_one_line(tmp_path):
    run = subprocess.run([str(BIN / 'recorder'), '--ros-args', '-p', "topics:=['bad name']",
                          '-p', f'output:={tmp_path / "bag"}'],
                         capture_output=True, text=True, timeout=60)
    one_line(run.returncode, run.stderr, "recorder: error: parameter 'topics': 'bad name' is "
             'no topic name')
    assert not (tmp_path / 'bag').exists()


# --- the controller on sim time ------------------------------------------------------------

@pytest.fixture
def make_rig(ros_context):
    from diff_drive_tracking.nodes.controller import Controller
    from node_harness import Harness
    from rclpy.parameter import Parameter
    made = []

    def make(announce=True, **values):
        harness = Harness(ros_context)
        overrides = [Parameter('use_sim_time', value=True)] + [
            Parameter(name, value=value) for name, value in values.items()]
        controller = harness.add(Controller(context=ros_context,
                                            parameter_overrides=overrides))
        made.extend([controller, harness])
        harness.wait_matched(harness.odom_pub)
        harness.wait_matched(harness.ref_accel_pub)
        harness.wait_publishers('cmd_vel')
        if announce:
            harness.announce(controller)
        return harness, controller

    yield make
    for node in made:
        node.destroy_node()


def track(harness, controller, t0, steps, *, t_ref0=1.0, frame_id='odom'):
    """Publish reference and odometry on it for ``steps`` periods from t0; return the time."""
    t = t0
    for _ in range(steps):
        ref = harness.publish_reference(CIRCLE, t, t0=t_ref0)
        harness.publish_odometry(t, (ref.x, ref.y, ref.heading), ref.speed,
                                 frame_id=frame_id)
        harness.spin_until(lambda: controller.input_stamps[0] == pytest.approx(t), 'odometry')
        t = round(t + PERIOD, 6)
        harness.tick(t, controller.get_clock())
    return t


def last_command(harness):
    return conv.twist_from_command(harness.commands[-1])


def zero_within_timeout(harness, controller, t_fault, status):
    """Tick one input timeout past the fault; the robot must be commanded zero by then."""
    t = t_fault
    while t < t_fault + TIMEOUT + PERIOD:
        t = round(t + PERIOD, 6)
        harness.tick(t, controller.get_clock())
    assert controller.status is status
    assert last_command(harness) == (0.0, 0.0)


def test_odometry_stamped_far_in_the_future_is_not_fresh():
    assert input_status(10.0, 40.0, 10.0, 0.5, None) is Status.FUTURE_ODOMETRY
    assert input_status(10.0, 10.3, 10.0, 0.5, None) is Status.TRACKING
    assert Status.FUTURE_ODOMETRY.commands_zero


@pytest.mark.parametrize('pose', [Pose2D(1e308, 1e308, 0.0), Pose2D(-1.7e308, 1e308, 1.0)])
def test_an_overflowing_state_gives_a_zero_command_and_a_status(pose):
    tracker = Tracker(ControllerConfig(law=Law.FF_FB), 0.02, 0.5)
    out = tracker.step(1.0, Odometry(1.0, MeasuredState(pose, 0.3)), [CIRCLE.sample(1.0)],
                       None)
    assert out.status is Status.LAW_FAILED and out.command == (0.0, 0.0)
    # and the next good odometry tracks again
    ref = CIRCLE.sample(1.02)
    good = Odometry(1.02, MeasuredState(Pose2D(ref.x, ref.y, float(ref.heading)), 0.3))
    assert tracker.step(1.02, good, [ref], None).status is Status.TRACKING


@pytest.mark.parametrize('quaternion', [(0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 2.0)])
def test_an_orientation_that_is_no_rotation_is_refused(quaternion):
    msg = OdometryMsg()
    q = msg.pose.pose.orientation
    q.x, q.y, q.z, q.w = quaternion
    with pytest.raises(conv.MessageError, match='quaternion norm'):
        conv.pose_from_odometry(msg)


@pytest.mark.ros
def test_one_odometry_stamped_30_s_ahead_then_silence_stops_the_robot(make_rig):
    harness, controller = make_rig()
    harness.tick(1.0, controller.get_clock())
    t = track(harness, controller, 1.0, 5)
    assert controller.status is Status.TRACKING
    ref = harness.publish_reference(CIRCLE, t, t0=1.0)
    harness.publish_odometry(t + 30.0, (ref.x, ref.y, ref.heading), ref.speed)
    harness.spin_until(lambda: controller.input_stamps[0] == pytest.approx(t + 30.0), 'odom')
    harness.tick(round(t + 0.02, 6), controller.get_clock())
    assert controller.status is Status.FUTURE_ODOMETRY
    assert last_command(harness) == (0.0, 0.0)


@pytest.mark.ros
def test_a_clock_that_jumps_back_clears_the_inputs_and_stops(make_rig):
    harness, controller = make_rig()
    harness.tick(5.0, controller.get_clock())
    track(harness, controller, 5.0, 5, t_ref0=5.0)
    assert controller.status is Status.TRACKING
    harness.set_clock(1.0)        # /clock reset: the time goes back 4 s
    harness.spin_until(lambda: controller.get_clock().now().nanoseconds < 2e9, 'the jump')
    harness.tick(1.02, controller.get_clock())
    assert controller.status is Status.NO_ODOMETRY
    assert last_command(harness) == (0.0, 0.0)


@pytest.mark.ros
def test_a_pose_in_another_frame_than_the_reference_stops_the_robot(make_rig):
    harness, controller = make_rig(announce=False)
    harness.announce(controller, frame_id='odom')
    harness.tick(1.0, controller.get_clock())
    t = track(harness, controller, 1.0, 5)
    assert controller.status is Status.TRACKING
    t = track(harness, controller, t, 1, frame_id='map')     # a localization node's frame
    assert controller.status is Status.FRAME_MISMATCH
    assert last_command(harness) == (0.0, 0.0)
    track(harness, controller, t, 2)                         # the frames agree again
    assert controller.status is Status.TRACKING


@pytest.mark.ros
def test_a_reference_stream_without_its_path_holds_zero(make_rig):
    harness, controller = make_rig(announce=False)
    harness.tick(1.0, controller.get_clock())
    t = track(harness, controller, 1.0, 5)
    assert controller.status is Status.NO_TRAJECTORY
    assert harness.commands and all(conv.twist_from_command(c) == (0.0, 0.0)
                                    for c in harness.commands)
    harness.announce(controller)
    track(harness, controller, t, 2)
    assert controller.status is Status.TRACKING


@pytest.mark.ros
def test_an_empty_path_mid_run_ramps_to_rest(make_rig):
    harness, controller = make_rig(max_linear_acceleration=2.0)
    harness.tick(1.0, controller.get_clock())
    t = track(harness, controller, 1.0, 10)
    assert controller.status is Status.TRACKING and last_command(harness).v > 0.3
    harness.publish_path(None, None)      # an empty Path
    harness.spin_until(lambda: controller.span == (-float('inf'), -float('inf')), 'cancel')
    # at 2 m/s^2 from 0.31 m/s: at rest within 8 periods, well inside one input timeout
    t = track(harness, controller, t, int(TIMEOUT / PERIOD))
    assert controller.status is Status.FINISHED
    assert last_command(harness) == (0.0, 0.0)


UNTIMED = [(0.0, 0.0), (0.5, 0.0), (1.0, 0.0)]   # (x, t) along +x, timed by the time law


def at_rest(t):
    return 0.0


@pytest.mark.ros
def test_a_plan_with_nan_is_ignored_and_the_robot_stays_still(path_rig):  # noqa: F811
    harness, controller = path_rig
    harness.tick(1.0, controller.get_clock())
    bad = plan_message(UNTIMED, timed=False)
    bad.poses[1].pose.position.x = float('nan')
    harness.plan_pub.publish(bad)
    drive(harness, controller, 1.0, 1.1, x_of_t=at_rest)
    # refused with a warning: nothing is followed and nothing but zero is ever sent
    assert controller.plan.span == (None, None)
    assert all(conv.twist_from_command(c) == (0.0, 0.0) for c in harness.commands)


@pytest.mark.ros
def test_a_plan_in_another_frame_than_the_odometry_is_not_followed(path_rig):  # noqa: F811
    harness, controller = path_rig
    harness.tick(1.0, controller.get_clock())
    harness.plan_pub.publish(plan_message(UNTIMED, timed=False, frame_id='map'))
    harness.spin_until(lambda: controller.plan.span != (None, None), 'the plan')
    drive(harness, controller, 1.0, 1.06, x_of_t=at_rest)
    assert controller.status is Status.FRAME_MISMATCH
    assert all(conv.twist_from_command(c) == (0.0, 0.0) for c in harness.commands)
    harness.plan_pub.publish(plan_message(UNTIMED, timed=False))
    harness.spin_until(lambda: controller.frames['reference'] == 'odom', 'the new plan')
    drive(harness, controller, 1.06, 1.12, x_of_t=at_rest)
    assert controller.status is Status.TRACKING and last_command(harness).v > 0.0


def test_localization_that_stops_stops_the_robot_after_max_dead_reckoning():
    estimator = EstimatorConfig(speed_source='estimate', pose_source='localization',
                                max_dead_reckoning=0.5)
    tracker = Tracker(ControllerConfig(law=Law.FF_FB, estimator=estimator), PERIOD, TIMEOUT)
    line = [CIRCLE.sample(k * PERIOD) for k in range(400)]
    statuses = []
    for k, ref in enumerate(line):
        t = ref.t
        pose = Pose2D(ref.x, ref.y, float(ref.heading))
        if k < 100:                                     # localization for the first 2 s
            tracker.observe_fix(t, pose)
        statuses.append(tracker.step(t, Odometry(t, MeasuredState(pose, float(ref.speed))),
                                     line[:k + 1], None).status)
    assert statuses[0] is Status.TRACKING and statuses[99] is Status.TRACKING
    # 0.5 m at the circle's 0.314 m/s: about 1.6 s on odometry alone, then zero
    stopped = statuses.index(Status.STALE_POSE)
    assert 0.5 / CIRCLE.sample(0.0).speed == pytest.approx((stopped - 99) * PERIOD, abs=0.05)
    assert set(statuses[stopped:]) == {Status.STALE_POSE}
    # without any pose: none yet
    fresh = Tracker(ControllerConfig(law=Law.FF_FB, estimator=estimator), PERIOD, TIMEOUT)
    odometry = Odometry(0.0, MeasuredState(Pose2D(1.0, 0.0, 1.57), 0.3))
    assert fresh.step(0.0, odometry, line[:1], None).status is Status.NO_POSE


@pytest.mark.parametrize('v, omega', [(1e308, 0.0), (0.0, -1e308), (float('nan'), 0.0),
                                      (float('inf'), 1.0), (1.5e3, 0.0)])
def test_a_command_beyond_any_base_is_refused(v, omega):
    """The simulator drops it with one warning and stops at cmd_timeout, as with no command."""
    from geometry_msgs.msg import Twist
    msg = Twist()
    msg.linear.x, msg.angular.z = v, omega
    with pytest.raises(conv.MessageError, match='velocity command'):
        conv.twist_from_command(msg)
    msg.linear.x, msg.angular.z = 999.0, -999.0
    assert conv.twist_from_command(msg) == (999.0, -999.0)


@pytest.mark.ros
def test_an_unknown_parameter_at_run_time_is_refused(make_rig):
    from rclpy.exceptions import ParameterNotDeclaredException
    from rclpy.parameter import Parameter
    _, controller = make_rig(announce=False)
    with pytest.raises(ParameterNotDeclaredException):
        controller.set_parameters([Parameter('max_linear_sped', value=0.1)])
    assert controller.get_parameter('max_linear_speed').value == 1.0


@pytest.mark.ros
def test_sim_time_without_a_clock_is_said(make_rig, capfd):
    from diff_drive_tracking.nodes.controller import NO_CLOCK_WARNING
    harness, controller = make_rig(announce=False)
    deadline = time.monotonic() + NO_CLOCK_WARNING + 1.0
    while time.monotonic() < deadline:
        harness.spinner.spin_once(timeout_sec=0.05)
    assert 'use_sim_time is true and no /clock came in 2 s' in capfd.readouterr().err
    assert harness.commands == []


def test_missed_periods_are_counted_in_the_core():
    overruns = Overruns(0.001, report_period=1.0)
    for k in range(10):
        overruns.tick(k * 0.001)                 # on time
    overruns.tick(0.019)                         # 10 periods later: 9 missed
    assert overruns.total_missed == 9
    assert overruns.report(0.5) is None          # not a second yet (first call starts it)
    assert overruns.report(1.6) == (9, 20)      # 45 %: more than the 2 % tolerated
    assert overruns.report(2.7) is None          # nothing missed since


@pytest.mark.ros
def test_missed_control_periods_are_counted_and_reported(make_rig, capfd):
    harness, controller = make_rig(announce=False)
    harness.tick(1.0, controller.get_clock())
    before = controller.overruns.total_missed
    harness.tick(1.2, controller.get_clock())     # ten periods pass, the timer runs once
    assert controller.overruns.total_missed - before == 9
    assert 'missed' not in capfd.readouterr().err
    # the report comes with the first cycle a second (node clock) after the first one:
    # stepped on time from here, no sleep
    for k in range(1, 41):
        harness.tick(round(1.2 + 0.02 * k, 6), controller.get_clock())
    assert 'missed 9 of ' in capfd.readouterr().err
    assert controller.overruns.total_missed - before == 9


# --- bags ----------------------------------------------------------------------------------

def odometry_bytes(stamp_ns, x):
    msg = OdometryMsg()
    conv.fill_odometry(msg, stamp_ns=stamp_ns, frame_id='odom', child_frame_id='base_link',
                       pose=Pose2D(x, 0.0, 0.0), twist=conv.Twist2D(0.1, 0.0))
    return serialize_message(msg)


def run_bag(path, count=3000, custom_data=None):
    """Write a small analysable run: reference halves and ground truth at 50 Hz."""
    with bag.BagWriter(path, custom_data=custom_data) as writer:
        for topic, msgtype in (('/reference/odom', ODOMETRY), ('/ground_truth', ODOMETRY),
                               ('/reference/accel', 'geometry_msgs/msg/AccelStamped')):
            writer.add_topic(topic, msgtype)
        for k in range(count):
            stamp = k * 20_000_000
            ref = CIRCLE.sample(k * PERIOD)
            odom, accel = OdometryMsg(), AccelStamped()
            conv.fill_reference(odom, accel, ref, stamp_ns=stamp, frame_id='odom',
                                child_frame_id='base_link')
            writer.write('/reference/odom', stamp, serialize_message(odom))
            writer.write('/reference/accel', stamp, serialize_message(accel))
            writer.write('/ground_truth', stamp, serialize_message(odom))
    return path


def damage(path):
    """Write 4 KB of random bytes into the middle of the bag's MCAP file."""
    mcap = next(Path(path).glob('*.mcap'))
    size = mcap.stat().st_size
    noise = random.Random(7).randbytes(4096)
    with mcap.open('r+b') as stream:
        stream.seek(size // 2)
        stream.write(noise)


def test_a_bag_the_recorder_lost_messages_of_says_so_in_its_analysis(tmp_path, capsys):
    from diff_drive_tracking.cli import main
    lost = run_bag(tmp_path / 'lost', custom_data={'lost_messages': '12 on /ground_truth'})
    assert main(['analyze', str(lost)]) == 0
    assert capsys.readouterr().out.rstrip().endswith(
        f'bag {lost}: the recorder lost 12 on /ground_truth (the metrics are of what it '
        'received)')
    assert main(['analyze', str(lost), '--json']) == 0
    assert json.loads(capsys.readouterr().out)[0]['lost_messages'] == '12 on /ground_truth'
    assert main(['analyze', str(run_bag(tmp_path / 'whole'))]) == 0
    assert 'the recorder lost' not in capsys.readouterr().out


def test_a_damaged_chunk_is_never_read_replayed_or_recovered_as_data(tmp_path, capsys):
    good = run_bag(tmp_path / 'good')
    assert bag.verify_bag(good) == 9000
    status, _ = ddt(['analyze', str(good)], capsys)
    assert status == 0
    damaged = run_bag(tmp_path / 'damaged')
    # its own messages before the damage (rclpy leaves CDR padding bytes as they were in
    # memory: two bags written alike need not hold the same bytes)
    original = [(topic, msgtype, stamp, bytes(data))
                for topic, msgtype, stamp, data in bag.read_messages(damaged)]
    damage(damaged)
    with pytest.raises(bag.BagError, match='damaged'):
        bag.verify_bag(damaged)
    one_line(*ddt(['analyze', str(damaged)], capsys), 'is damaged or unreadable')
    # recovery keeps the messages before the damaged chunk, and none of its bytes
    status, _ = ddt(['recover', str(damaged), '--output', str(tmp_path / 'saved')], capsys)
    assert status == 0
    saved = [(topic, msgtype, stamp, bytes(data))
             for topic, msgtype, stamp, data in bag.read_messages(tmp_path / 'saved')]
    assert 0 < len(saved) < len(original)
    assert saved == original[:len(saved)]


@pytest.mark.ros
def test_a_damaged_bag_is_not_replayed(tmp_path):
    damaged = run_bag(tmp_path / 'damaged')
    damage(damaged)
    run = subprocess.run([str(BIN / 'ddt'), 'replay', str(damaged), '--start-delay', '0'],
                         capture_output=True, text=True, timeout=60)
    one_line(run.returncode, run.stderr, 'is damaged or unreadable')


def test_a_topic_of_the_wrong_type_is_named(tmp_path, capsys):
    from std_msgs.msg import String
    path = run_bag(tmp_path / 'run', count=10)
    other = tmp_path / 'typed'
    with bag.BagWriter(other) as writer:
        for topic, msgtype, log_time, data in bag.read_messages(path):
            if not writer.has_topic(topic):
                writer.add_topic(topic, msgtype)
            writer.write(topic, log_time, data)
        writer.add_topic('/odom', 'std_msgs/msg/String')
        writer.write('/odom', 0, serialize_message(String(data='not odometry')))
    one_line(*ddt(['analyze', str(other)], capsys),
             "topic '/odom' has type std_msgs/msg/String; as the odom topic it must be "
             'nav_msgs/msg/Odometry')


def test_undecodable_bytes_are_named_by_topic(tmp_path, capsys):
    path = tmp_path / 'garbled'
    with bag.BagWriter(path) as writer:
        writer.add_topic('/ground_truth', ODOMETRY)
        writer.write('/ground_truth', 0, b'\x00\x01\x00\x00' + b'\xff' * 7)
    one_line(*ddt(['analyze', str(path)], capsys),
             f"bag '{path}': topic '/ground_truth': a message cannot be decoded as "
             'nav_msgs/msg/Odometry')


def test_plots_into_a_place_that_cannot_hold_them(tmp_path, capsys):
    path = run_bag(tmp_path / 'run', count=100)
    (tmp_path / 'file').write_text('')
    one_line(*ddt(['analyze', str(path), '--plots', str(tmp_path / 'file' / 'figures')],
                  capsys), 'cannot write the figures: Not a directory')


@pytest.mark.ros
def test_a_fault_in_a_callback_stops_the_robot_and_the_node(make_rig, capfd):
    harness, controller = make_rig()
    harness.tick(1.0, controller.get_clock())
    t = track(harness, controller, 1.0, 5)
    assert controller.status is Status.TRACKING
    assert last_command(harness) != (0.0, 0.0)

    def step(*args, **kwargs):
        raise RuntimeError('injected fault')

    controller.tracker.step = step
    capfd.readouterr()
    t = track(harness, controller, t, 1)
    harness.spin_until(lambda: last_command(harness) == (0.0, 0.0), 'the zero')
    assert controller.failed
    heard = len(harness.commands)
    for _ in range(5):       # inputs go on: the failed node takes none and commands nothing
        ref = harness.publish_reference(CIRCLE, t, t0=1.0)
        harness.publish_odometry(t, (ref.x, ref.y, ref.heading), ref.speed)
        t = round(t + PERIOD, 6)
        harness.tick(t, controller.get_clock())
    assert len(harness.commands) == heard
    assert controller.input_stamps[0] < t - 5 * PERIOD
    captured = capfd.readouterr()
    errors = [line for line in (captured.out + captured.err).splitlines()
              if 'internal error' in line]
    assert len(errors) == 1 and 'RuntimeError: injected fault' in errors[0], captured
