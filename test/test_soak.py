"""ddt bench --soak: the four nodes as processes, the bag held against what they published."""

import json
import math

from diff_drive_tracking.cli import main
from diff_drive_tracking.nodes.node_main import Publications
from diff_drive_tracking.studies.bench import write_run
from diff_drive_tracking.studies.soak import laps, Memory, messages
import pytest

pytestmark = pytest.mark.ros   # the nodes' module and the bench import the ROS stack
SIMULATOR_TOPICS = ('/odom', '/ground_truth', '/joint_states')


def test_a_short_soak_loses_nothing_and_reports_every_figure(tmp_path, capsys):
    """Every message published to a subscriber is in the bag; every process ends cleanly."""
    assert main(['bench', '--soak', '12', '--output', str(tmp_path / 'soak'), '--json']) == 0
    result = json.loads(capsys.readouterr().out)
    assert result['exit_codes'] == {'recorder': 0, 'trajectory_publisher': 0,
                                    'controller': 0, 'simulator': 0}
    messages = result['messages']
    assert set(messages) == {'/reference/path', '/reference/odom', '/reference/accel',
                             '/odom', '/ground_truth', '/cmd_vel', '/tracking_error',
                             '/joint_states'}
    for topic, counts in messages.items():
        assert counts['published'] > 0, topic
        assert counts['lost'] == 0, (topic, counts)
    for topic in SIMULATOR_TOPICS:
        # the simulator held still until the recorder listened: the bag has all of it
        assert messages[topic]['before_any_subscriber'] == 0, topic
        assert messages[topic]['in_bag'] == messages[topic]['published'], topic
    # 50 Hz odometry for at least the 12 s of reference (and the 2 s start delay)
    assert messages['/odom']['in_bag'] >= 50 * 12
    missed = result['missed_periods']
    assert missed['periods'] >= 50 * 12 and 0 <= missed['missed'] <= missed['periods']
    for name in ('recorder', 'trajectory_publisher', 'controller', 'simulator'):
        memory = result['memory'][name]
        assert 10.0 < memory['start_mb'] < 2000.0 and math.isfinite(memory['growth_mb_per_h'])
    assert result['laps'] == []   # 12 s is no whole lap of the 40 s circle


def test_lap_rmse_of_a_bag_one_centimetre_off_a_circle(tmp_path):
    """The robot 1 cm outside (x + 1 cm) a 20 s circle: each lap's RMSE is 1 cm in x, 0 in y."""
    write_run(tmp_path / 'bag', 50.0)
    rows = laps(tmp_path / 'bag', 20.0)
    assert [row[0] for row in rows] == [1, 2]
    for _, rmse_x, rmse_y, samples in rows:
        assert rmse_x == pytest.approx(0.01, abs=1e-9) and rmse_y == pytest.approx(0.0, abs=1e-9)
        assert samples == 1000   # 20 s at 50 Hz


def test_a_message_sent_as_the_subscriber_matched_and_in_the_bag_is_no_loss():
    # the controller said 848 published, 7 before any subscriber; the bag holds 842: one
    # of the 7 went out as the recorder matched and reached it
    assert messages([848, 7], 842) == {'published': 848, 'before_any_subscriber': 6,
                                       'in_bag': 842, 'lost': 0}
    assert messages([848, 7], 841)['lost'] == 0          # as counted
    assert messages([848, 7], 839)['lost'] == 2          # heard, and not in the bag
    assert messages([10, 0], 11)['lost'] == -1           # more in the bag than sent: said


def test_memory_growth_is_the_slope_after_the_warm_up():
    memory = Memory('node', [(0.0, 50.0), (10.0, 100.0), (20.0, 100.5), (30.0, 101.0)])
    figures = memory.figures(warm_up=10.0)
    assert figures['start_mb'] == 100.0 and figures['end_mb'] == 101.0
    assert figures['growth_mb_per_h'] == pytest.approx(0.05 * 3600.0)


def test_a_nodes_closing_line_is_read_back():
    log = ('[INFO] [1.0] [controller]: missed 0 of 10 control periods in all\n'
           '[INFO] [1.1] [controller]: published {"/cmd_vel": [10, 2]}\n')
    assert Publications.read(log) == {'/cmd_vel': [10, 2]}
    assert Publications.read('no closing line') is None
