"""Bags without ROS: writing, reading back, recovery of a cut-off file, analysis of a bag."""

import math
import shutil

from diff_drive_tracking.bags import analysis, bag
from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.core.model import Pose2D, Twist2D
from diff_drive_tracking.core.trajectories import Circle
import numpy as np
import pytest
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness,
                                QosReliability, QosTime)

pytestmark = pytest.mark.ros   # the module imports the ROS stack

STORE = bag.TYPESTORE
ODOMETRY = 'nav_msgs/msg/Odometry'
INFINITE = QosTime(9223372036, 854775807)
LATCHED = Qos(QosHistory.UNKNOWN, 0, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL,
              INFINITE, INFINITE, QosLiveliness.AUTOMATIC, INFINITE, False)


def odometry(stamp_ns, x, y=0.0, theta=0.0, v=0.0):
    """Return a rosbags Odometry filled by the conversion module, and its CDR bytes."""
    types = STORE.types
    msg = types[ODOMETRY](
        header=types['std_msgs/msg/Header'](
            stamp=types['builtin_interfaces/msg/Time'](sec=0, nanosec=0), frame_id=''),
        child_frame_id='',
        pose=types['geometry_msgs/msg/PoseWithCovariance'](
            pose=types['geometry_msgs/msg/Pose'](
                position=types['geometry_msgs/msg/Point'](x=0.0, y=0.0, z=0.0),
                orientation=types['geometry_msgs/msg/Quaternion'](
                    x=0.0, y=0.0, z=0.0, w=1.0)),
            covariance=[0.0] * 36),
        twist=types['geometry_msgs/msg/TwistWithCovariance'](
            twist=types['geometry_msgs/msg/Twist'](
                linear=types['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0),
                angular=types['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)),
            covariance=[0.0] * 36))
    conv.fill_odometry(msg, stamp_ns=stamp_ns, frame_id='odom', child_frame_id='base_link',
                       pose=Pose2D(x, y, theta), twist=Twist2D(v, 0.0))
    return msg, serialized(msg)


def serialized(msg):
    """Return rosbags CDR bytes of an Odometry (its serializer wants numpy covariances)."""
    if hasattr(msg, 'pose') and hasattr(msg.pose, 'covariance'):
        msg.pose.covariance = np.array(msg.pose.covariance, dtype=np.float64)
        msg.twist.covariance = np.array(msg.twist.covariance, dtype=np.float64)
    return STORE.serialize_cdr(msg, msg.__msgtype__)


def test_a_written_bag_reads_back_byte_for_byte_with_its_qos_and_custom_data(tmp_path):
    written = []
    with bag.BagWriter(tmp_path / 'run', custom_data={'law': 'fb'}) as writer:
        writer.add_topic('/odom', ODOMETRY, [LATCHED])
        for k in range(50):
            _, data = odometry(k * 20_000_000, 0.01 * k)
            writer.write('/odom', k * 20_000_000, data)
            written.append(bytes(data))
    info = bag.bag_info(tmp_path / 'run')
    assert info.custom_data == {'law': 'fb'}
    assert info.topics['/odom'].count == 50 and info.message_count == 50
    assert info.topics['/odom'].offered_qos == (LATCHED,)
    assert info.duration_ns == 49 * 20_000_000
    read = list(bag.read_messages(tmp_path / 'run'))
    assert [bytes(data) for _, _, _, data in read] == written
    assert [t for _, _, t, _ in read] == [k * 20_000_000 for k in range(50)]


def test_an_existing_bag_is_never_overwritten(tmp_path):
    (tmp_path / 'run').mkdir()
    with pytest.raises(bag.BagError, match='exists already'):
        bag.BagWriter(tmp_path / 'run')


def test_an_unknown_type_is_refused_by_name(tmp_path):
    with bag.BagWriter(tmp_path / 'run') as writer:
        with pytest.raises(bag.BagError, match="'my_msgs/msg/Thing' is not in the Jazzy"):
            writer.add_topic('/thing', 'my_msgs/msg/Thing')


def test_an_unclosed_bag_says_how_to_recover_it(tmp_path):
    writer = bag.BagWriter(tmp_path / 'run')
    writer.add_topic('/odom', ODOMETRY)
    with pytest.raises(bag.BagError, match='ddt recover'):
        bag.bag_info(tmp_path / 'run')
    writer.close()
    with pytest.raises(bag.BagError, match='no such directory'):
        bag.bag_info(tmp_path / 'elsewhere')


@pytest.mark.parametrize('cut', [0, 1, 100, 1000], ids=lambda c: f'cut{c}')
def test_recovery_keeps_every_flushed_message_of_a_cut_off_file(tmp_path, cut):
    """A writer killed after a flush: the flushed messages survive, whatever follows."""
    writer = bag.BagWriter(tmp_path / 'run')
    writer.add_topic('/odom', ODOMETRY, [LATCHED])
    for k in range(120):
        writer.write('/odom', k * 1000, odometry(k * 1000, float(k))[1])
        if k == 79:
            writer.flush()
            flushed = (tmp_path / 'run' / 'run.mcap').stat().st_size
    writer.flush()   # the last 40 are in a second chunk...
    writer.close()
    # ...which a kill loses when it lands before that chunk is complete
    killed = tmp_path / 'killed'
    killed.mkdir()
    data = (tmp_path / 'run' / 'run.mcap').read_bytes()
    (killed / 'killed.mcap').write_bytes(data[:flushed + cut])
    recovery = bag.recover_bag(killed)
    assert not recovery.complete
    assert recovery.counts == {'/odom': 80}
    back = list(bag.read_messages(recovery.output))
    assert [bag.deserialize(d, ODOMETRY).pose.pose.position.x for *_, d in back] == \
        [float(k) for k in range(80)]
    assert bag.bag_info(recovery.output).topics['/odom'].offered_qos == (LATCHED,)


def test_recovery_of_a_complete_file_says_so_and_keeps_everything(tmp_path):
    with bag.BagWriter(tmp_path / 'run') as writer:
        writer.add_topic('/odom', ODOMETRY)
        for k in range(10):
            writer.write('/odom', k, odometry(k, float(k))[1])
    shutil.move(str(tmp_path / 'run' / 'metadata.yaml'), str(tmp_path / 'metadata.old'))
    recovery = bag.recover_bag(tmp_path / 'run', tmp_path / 'again')
    assert recovery.complete and recovery.messages == 10
    with pytest.raises(bag.BagError, match='exists already'):
        bag.recover_bag(tmp_path / 'run', tmp_path / 'again')


@pytest.mark.parametrize('topic, role', [
    ('/odom', 'odom'), ('/robot/odom', 'odom'), ('/reference/odom', 'reference/odom'),
    ('/robot/reference/odom', 'reference/odom'), ('/ground_truth', 'ground_truth'),
    ('/cmd_vel', 'cmd_vel'), ('/clock', 'clock'), ('/camera/image', None),
    ('/my_odom', None),
])
def test_topic_roles_go_by_the_end_of_the_name(topic, role):
    assert analysis.topic_role(topic) == role


def test_analysis_of_a_bag_equals_the_metrics_of_the_same_messages_fed_live(tmp_path):
    """The bag path and the live path share RunRecord: same messages, same metrics."""
    circle = Circle(radius=1.0, period=20.0)
    accel_type = 'geometry_msgs/msg/AccelStamped'
    types = STORE.types
    live = analysis.RunRecord()
    with bag.BagWriter(tmp_path / 'run') as writer:
        writer.add_topic('/ground_truth', ODOMETRY)
        writer.add_topic('/reference/odom', ODOMETRY)
        writer.add_topic('/reference/accel', accel_type)
        for k in range(101):
            t = k * 0.02
            stamp = conv.seconds_to_nanoseconds(1.0 + t)
            sample = circle.sample(t)
            ref, _ = odometry(0, 0.0)
            accel = types[accel_type](
                header=types['std_msgs/msg/Header'](
                    stamp=types['builtin_interfaces/msg/Time'](sec=0, nanosec=0),
                    frame_id=''),
                accel=types['geometry_msgs/msg/Accel'](
                    linear=types['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0),
                    angular=types['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)))
            conv.fill_reference(ref, accel, sample, stamp_ns=stamp, frame_id='odom',
                                child_frame_id='base_link')
            truth, _ = odometry(stamp, float(sample.x) + 0.01 * math.sin(t),
                                float(sample.y) - 0.02, float(sample.heading))
            for topic, msg in (('/ground_truth', truth), ('/reference/odom', ref),
                               ('/reference/accel', accel)):
                writer.write(topic, stamp, serialized(msg))
                live.add(analysis.topic_role(topic), msg)
    run = analysis.analyze_bag(tmp_path / 'run')
    assert run.metrics == live.metrics()
    assert run.metrics.samples == 101
    assert run.metrics.rmse_y == pytest.approx(0.02, abs=1e-9)
    assert run.label == 'run' and run.law is None and run.event_times == ()


def test_a_message_holding_nan_is_counted_and_left_out():
    record = analysis.RunRecord()
    good, _ = odometry(1000, 1.0)
    bad, _ = odometry(2000, 1.0)
    bad.pose.pose.position.x = float('nan')
    record.add('ground_truth', good)
    record.add('ground_truth', bad)
    assert list(record.truth) == [1000] and record.refused == 1


@pytest.mark.parametrize('command, message', [
    (['analyze', 'none'], "bag 'none': no such directory"),
    (['recover', '.'], "bag '.': expected one .mcap file to recover, found 0"),
    (['analyze', 'empty'], "bag 'empty': no run to analyse: the run has no reference"),
])
def test_bag_commands_refuse_bad_input_in_one_line(tmp_path, capsys, monkeypatch, command,
                                                   message):
    from diff_drive_tracking.cli import main
    with bag.BagWriter(tmp_path / 'empty') as writer:
        writer.add_topic('/odom', ODOMETRY)
        writer.write('/odom', 0, odometry(0, 1.0)[1])
    monkeypatch.chdir(tmp_path)
    assert main(command) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith('ddt: error: ' + message)
