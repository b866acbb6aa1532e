"""The recorder and the player on a real ROS graph: in this process and as processes."""

import os
import signal
import subprocess
import sys
import threading
import time

from diff_drive_tracking.bags import bag
from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.core.model import Pose2D, Twist2D
from diff_drive_tracking.nodes import qos
from diff_drive_tracking.nodes.recorder import record, Recorder
from diff_drive_tracking.nodes.replay import play, Player
from geometry_msgs.msg import PoseStamped, Twist
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from nav_msgs.msg import Odometry, Path
from node_harness import heard_by
from process_harness import BIN, Processes
import pytest
from rclpy.duration import Duration
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
import yaml

pytestmark = pytest.mark.ros
WAIT = 30.0          # [s] bound on discovery and delivery (a bound, not a measurement)
RATE = 1000.0        # [Hz] odometry and commands of the no-loss test
BURST = 2000         # messages of each
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def spin_until(executor, condition, what, timeout=WAIT):
    start = time.monotonic()
    while not condition():
        if time.monotonic() - start > timeout:
            raise AssertionError(f'timed out waiting for {what}')
        executor.spin_once(timeout_sec=0.01)


def odometry(k):
    msg = Odometry()
    conv.fill_odometry(msg, stamp_ns=1_000_000_000 + k * 1_000_000, frame_id='odom',
                       child_frame_id='base_link', pose=Pose2D(0.001 * k, -0.002 * k, 0.0),
                       twist=Twist2D(0.3, 0.1))
    return msg


def command(k):
    msg = Twist()
    conv.fill_command(msg, Twist2D(float(k), 0.0))
    return msg


def reference_path():
    path = Path()
    for k in range(3):
        pose = PoseStamped()
        conv.fill_stamp(pose.header.stamp, k * 1_000_000_000)
        pose.pose.position.x = float(k)
        path.poses.append(pose)
    path.header.frame_id = 'odom'
    return path


@pytest.fixture
def recorded(ros_context, tmp_path):
    """Record a latched Path published before the recorder started, and 100 odometry."""
    source = Node('source', context=ros_context)
    path_pub = source.create_publisher(Path, 'reference/path', LATCHED)
    odom_pub = source.create_publisher(Odometry, 'odom', 10)
    path_pub.publish(reference_path())
    recorder = Recorder(context=ros_context, parameter_overrides=[
        Parameter('output', value=str(tmp_path / 'bag')),
        Parameter('topics', value=['reference/path', 'odom'])])
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(source)
    executor.add_node(recorder)
    spin_until(executor, lambda: not recorder.pending_topics() and
               heard_by(source, odom_pub, 'recorder'), 'the recorder to subscribe')
    spin_until(executor, lambda: recorder.counts.get('/reference/path') == 1, 'the latched Path')
    sent = [odometry(k) for k in range(100)]
    for msg in sent:
        odom_pub.publish(msg)
    spin_until(executor, lambda: recorder.counts['/odom'] == 100, 'every odometry message')
    hash_seen = str(source.get_publishers_info_by_topic('/odom')[0].topic_type_hash)
    recorder.stop()
    recorder.destroy_node()
    source.destroy_node()
    return tmp_path / 'bag', sent, hash_seen


def test_recorded_bytes_are_what_was_published_and_three_decoders_agree(recorded):
    path, sent, _ = recorded
    messages = [(t, d) for topic, _, t, d in bag.read_messages(path) if topic == '/odom']
    # the bytes as received decode to what was sent (equal bytes cannot be asked for: rclpy
    # leaves the CDR padding between fields as it was in memory)
    assert [deserialize_message(bytes(d), Odometry) for _, d in messages] == sent
    ours = [bag.deserialize(d, 'nav_msgs/msg/Odometry') for _, d in messages]
    rclpy_view = [deserialize_message(bytes(d), Odometry) for _, d in messages]
    with (path / 'bag.mcap').open('rb') as stream:
        independent = [decoded for _, channel, _, decoded in
                       make_reader(stream, decoder_factories=[DecoderFactory()])
                       .iter_decoded_messages() if channel.topic == '/odom']
    assert len(ours) == len(rclpy_view) == len(independent) == len(sent)
    for msg, a, b, c in zip(sent, ours, rclpy_view, independent):
        expected = (conv.header_stamp_nanoseconds(msg), conv.pose_from_odometry(msg),
                    conv.twist_from_odometry(msg), list(msg.pose.covariance),
                    msg.child_frame_id)
        for decoded in (a, b, c):
            assert (conv.header_stamp_nanoseconds(decoded), conv.pose_from_odometry(decoded),
                    conv.twist_from_odometry(decoded), list(decoded.pose.covariance),
                    decoded.child_frame_id) == expected


def test_the_latched_path_is_recorded_with_the_offered_qos(recorded):
    path, _, _ = recorded
    [(_, msgtype, _, data)] = list(bag.read_messages(path, ['/reference/path']))
    assert msgtype == 'nav_msgs/msg/Path'
    assert [p.pose.position.x for p in deserialize_message(bytes(data), Path).poses] == \
        [0.0, 1.0, 2.0]
    [offered] = bag.bag_info(path).topics['/reference/path'].offered_qos
    assert offered.durability.name == 'TRANSIENT_LOCAL'
    assert offered.reliability.name == 'RELIABLE'


def test_metadata_has_every_field_jazzy_rosbag2_reads(recorded):
    """The fields and kinds that rosbag2_storage's YAML decoder of version 9 requires."""
    path, sent, hash_seen = recorded
    info = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert isinstance(info['duration']['nanoseconds'], int)
    assert isinstance(info['starting_time']['nanoseconds_since_epoch'], int)
    assert info['message_count'] == len(sent) + 1
    assert info['relative_file_paths'] == ['bag.mcap'] and (path / 'bag.mcap').is_file()
    assert isinstance(info['compression_format'], str)
    assert isinstance(info['compression_mode'], str)
    [file_info] = info['files']
    assert file_info['path'] == 'bag.mcap' and file_info['message_count'] == len(sent) + 1
    assert isinstance(file_info['starting_time']['nanoseconds_since_epoch'], int)
    assert isinstance(file_info['duration']['nanoseconds'], int)
    assert isinstance(info['custom_data'], dict) and isinstance(info['ros_distro'], str)
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert {name: t['message_count'] for name, t in topics.items()} == \
        {'/odom': len(sent), '/reference/path': 1}
    odom = topics['/odom']['topic_metadata']
    assert odom['type'] == 'nav_msgs/msg/Odometry' and odom['serialization_format'] == 'cdr'
    assert odom['type_description_hash'] == hash_seen   # what rclpy's publisher announces
    for profile in odom['offered_qos_profiles']:
        assert set(profile) == {'history', 'depth', 'reliability', 'durability', 'deadline',
                                'lifespan', 'liveliness', 'liveliness_lease_duration',
                                'avoid_ros_namespace_conventions'}


@pytest.fixture
def timed_bag(tmp_path):
    """Write 51 odometry messages at 50 Hz over 1 s, and a latched Path at the start."""
    sent = [odometry(k) for k in range(51)]
    with bag.BagWriter(tmp_path / 'timed') as writer:
        writer.add_topic('/reference/path', 'nav_msgs/msg/Path', [qos.to_bag(LATCHED)])
        writer.add_topic('/odom', 'nav_msgs/msg/Odometry')
        writer.write('/reference/path', 5 * conv.NANOSECONDS,
                     serialize_message(reference_path()))
        for k, msg in enumerate(sent):
            writer.write('/odom', 5 * conv.NANOSECONDS + k * 20_000_000, serialize_message(msg))
    return tmp_path / 'timed', sent


def test_player_republishes_every_message_in_order_with_its_timing_and_clock(
        timed_bag, ros_context):
    path, sent = timed_bag
    got, clock, late_paths = [], [], []
    listener = Node('replay_listener', context=ros_context)
    listener.create_subscription(Odometry, 'odom', got.append, 1000)
    listener.create_subscription(Clock, '/clock', clock.append, 1000)
    start = time.monotonic()
    player = Player(context=ros_context, parameter_overrides=[
        Parameter('bag', value=str(path)), Parameter('rate', value=2.0),
        Parameter('clock', value=True), Parameter('start_delay', value=2.0)])
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(listener)
    executor.add_node(player)
    assert player.scheduled == len(sent) + 1
    assert play(player, executor) == len(sent) + 1
    elapsed = time.monotonic() - start
    spin_until(executor, lambda: len(got) == len(sent), 'every replayed odometry message')
    assert got == sent
    # never early: the start delay, then the recorded second at twice the speed
    assert elapsed >= 2.0 + 1.0 / 2.0
    spin_until(executor, lambda: conv.stamp_to_nanoseconds(clock[-1].clock) == 6_000_000_000,
               "the /clock of the bag's last message")
    times = [conv.stamp_to_nanoseconds(c.clock) for c in clock]
    assert times == sorted(times) and times[0] == 5_000_000_000
    # besides one /clock per message time, periodic ones in between (every 0.01 s of bag
    # time while the player keeps up; how many depends on scheduling, so only that they exist)
    assert len(set(times)) > len(sent)
    # the Path is latched again: a subscriber that comes after the replay still gets it
    listener.create_subscription(Path, 'reference/path', late_paths.append, LATCHED)
    spin_until(executor, lambda: late_paths, 'the latched Path')
    player.destroy_node()
    listener.destroy_node()


# --- the recorder as a process ------------------------------------------------------------

@pytest.fixture
def processes(tmp_path):
    started = Processes(tmp_path)
    yield started
    started.stop_all()


def publish_burst(ros_context, depth=BURST, settle=0.0, each=None):
    """
    Publish BURST odometry and commands at RATE each, once the recorder is matched.

    With the default ``depth`` the publishers keep every message, so that what a recorder
    starved of CPU missed is sent again (a publisher's history, not the recorder's). Returns
    once the recorder acknowledged every message kept, and ``settle`` [s] later;
    ``each(k, publishers)`` runs before message k, and ``each(BURST, publishers)`` after the
    last.
    """
    node = Node('burst', context=ros_context)
    publishers = [node.create_publisher(Odometry, 'odom', depth),
                  node.create_publisher(Twist, 'cmd_vel', depth)]
    deadline = time.monotonic() + WAIT
    while not all(heard_by(node, pub, 'recorder') for pub in publishers):
        assert time.monotonic() < deadline, 'the recorder never subscribed'
        time.sleep(0.05)
    next_time = time.perf_counter()
    for k in range(BURST):
        if each is not None:
            each(k, publishers)
        publishers[0].publish(odometry(k))
        publishers[1].publish(command(k))
        next_time += 1.0 / RATE
        time.sleep(max(0.0, next_time - time.perf_counter()))
    if each is not None:
        each(BURST, publishers)
    for pub in publishers:
        assert pub.wait_for_all_acked(Duration(seconds=WAIT)), 'the recorder never acknowledged'
    time.sleep(settle)
    node.destroy_node()


def assert_every_message(path):
    """Check that the bag holds BURST odometry and BURST commands, in publishing order."""
    odom = [bag.deserialize(d, t) for topic, t, _, d in bag.read_messages(path, ['/odom'])]
    cmds = [bag.deserialize(d, t) for topic, t, _, d in bag.read_messages(path, ['/cmd_vel'])]
    assert [round(o.pose.pose.position.x * 1000) for o in odom] == list(range(BURST))
    assert [int(c.linear.x) for c in cmds] == list(range(BURST))


RECORDER_ARGS = ('-p', 'topics:=[odom, cmd_vel]', '-p', 'flush_period:=0.1')


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM], ids=['SIGINT', 'SIGTERM'])
def test_a_signal_closes_a_complete_bag_holding_every_message_at_1khz(
        processes, ros_context, tmp_path, sig):
    output = tmp_path / 'run'
    if sig == signal.SIGINT:
        recorder = processes.start('recorder', '-p', f'output:={output}', *RECORDER_ARGS)
    else:   # the same node through `ddt record`
        recorder = subprocess.Popen(
            [str(BIN / 'ddt'), 'record', '-o', str(output), '--topics', 'odom', 'cmd_vel',
             '--ros-args', '-p', 'flush_period:=0.1'],
            stdout=open(tmp_path / 'ddt.log', 'w'), stderr=subprocess.STDOUT)
        recorder.log_path = str(tmp_path / 'ddt.log')
        processes.started.append(recorder)
    publish_burst(ros_context)   # the signal comes as the last messages are acknowledged
    assert processes.stop(recorder, sig) == 0, Processes.log(recorder)[-2000:]
    assert 'Traceback' not in Processes.log(recorder)
    assert 'the middleware lost' not in Processes.log(recorder)
    info = bag.bag_info(output)
    assert {name: t.count for name, t in info.topics.items()} == \
        {'/odom': BURST, '/cmd_vel': BURST}
    assert_every_message(output)


def recording_in_process(ros_context, path, depth=10, topics=(('odom', Odometry),)):
    """
    Return a source node, its publishers, a Recorder of their topics, and its executor.

    The recorder writes to ``path``; the executor spins it alone; it has subscribed to every
    topic when this returns.
    """
    source = Node('source', context=ros_context)
    publishers = [source.create_publisher(msgtype, topic, depth) for topic, msgtype in topics]
    recorder = Recorder(context=ros_context, parameter_overrides=[
        Parameter('output', value=str(path)),
        Parameter('topics', value=[topic for topic, _ in topics])])
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(recorder)
    spin_until(executor, lambda: all(heard_by(source, pub, 'recorder') for pub in publishers),
               'the recorder')
    return source, publishers, recorder, executor


def test_a_stop_while_messages_wait_writes_them_before_the_bag_closes(ros_context, tmp_path):
    """500 odometry and 500 commands received, none taken yet: a stop writes them all."""
    source, publishers, recorder, executor = recording_in_process(
        ros_context, tmp_path / 'bag', 500, (('odom', Odometry), ('cmd_vel', Twist)))
    for k in range(500):
        publishers[0].publish(odometry(k))
        publishers[1].publish(command(k))
    for pub in publishers:     # in the recorder's queues, not spun yet
        assert pub.wait_for_all_acked(Duration(seconds=WAIT))
    assert recorder.counts == {'/odom': 0, '/cmd_vel': 0}
    stop = threading.Event()
    stop.set()                 # a signal came before the recorder spun again
    record(recorder, executor, stop)
    recorder.stop()
    assert bag.bag_info(tmp_path / 'bag').topics['/odom'].count == 500
    assert bag.bag_info(tmp_path / 'bag').topics['/cmd_vel'].count == 500
    recorder.destroy_node()
    source.destroy_node()


def test_a_topic_that_goes_on_arriving_does_not_hold_the_stop(ros_context, tmp_path):
    """Odometry at 100 Hz on and on: the stop writes what waits and closes, not 1 s on."""
    source, (odom_pub,), recorder, executor = recording_in_process(ros_context, tmp_path / 'bag')
    publishing = threading.Event()

    def publish():
        k = 0
        while not publishing.is_set():
            odom_pub.publish(odometry(k))
            k += 1
            time.sleep(0.01)

    thread = threading.Thread(target=publish)
    thread.start()
    try:
        spin_until(executor, lambda: recorder.counts.get('/odom', 0) >= 20, 'odometry')
        before = recorder.counts['/odom']
        stop = threading.Event()
        stop.set()
        record(recorder, executor, stop)
        during = recorder.counts['/odom'] - before
    finally:
        publishing.set()
        thread.join()
    recorder.stop()
    assert during <= 20, f'{during} messages written after the stop (100 Hz)'
    recorder.destroy_node()
    source.destroy_node()


def test_a_starved_recorder_counts_says_and_keeps_what_was_lost(
        processes, ros_context, tmp_path):
    """
    Publishers keeping 10 messages, and the recorder stopped for 1.5 s of the burst.

    The publishers' history cannot send again what the recorder missed: every message is
    either in the bag or counted lost, per topic, said once when the first goes and in the
    closing line, and kept in the bag's custom data (which ``ddt analyze`` repeats).
    """
    output = tmp_path / 'run'
    recorder = processes.start('recorder', '-p', f'output:={output}', *RECORDER_ARGS)

    def starve(k, publishers):
        if k in (200, 1700):
            os.kill(recorder.pid, signal.SIGSTOP if k == 200 else signal.SIGCONT)

    publish_burst(ros_context, depth=10, each=starve)
    assert processes.stop(recorder, signal.SIGINT) == 0, Processes.log(recorder)[-2000:]
    log = Processes.log(recorder)
    info = bag.bag_info(output)
    counts = {name: t.count for name, t in info.topics.items()}
    lost = {topic: BURST - counts[topic] for topic in counts}
    assert sum(lost.values()) > 0, 'the recorder was not starved enough to lose messages'
    said = ', '.join(f'{lost[topic]} on {topic}' for topic in sorted(lost) if lost[topic])
    assert info.custom_data['lost_messages'] == said
    assert log.count('the middleware lost') == sum(1 for n in lost.values() if n)
    closing = [line for line in log.splitlines() if 'closed:' in line]
    assert len(closing) == 1 and closing[0].endswith(f'; lost {said}')


def test_after_sigkill_ddt_recovers_every_flushed_message(processes, ros_context, tmp_path):
    output = tmp_path / 'run'
    recorder = processes.start('recorder', '-p', f'output:={output}', *RECORDER_ARGS)
    publish_burst(ros_context, settle=1.0)   # flushed (flush_period 0.1 s)
    recorder.kill()
    recorder.wait()
    assert not (output / 'metadata.yaml').exists()
    refused = subprocess.run([str(BIN / 'ddt'), 'analyze', str(output)], capture_output=True,
                             text=True, timeout=60)
    assert refused.returncode == 2 and 'ddt recover' in refused.stderr
    assert len(refused.stderr.strip().splitlines()) == 1 and 'Traceback' not in refused.stderr
    recover = subprocess.run([str(BIN / 'ddt'), 'recover', str(output)], capture_output=True,
                             text=True, timeout=60)
    assert recover.returncode == 0, recover.stderr
    assert f'recovered {2 * BURST} messages on 2 topics' in recover.stdout
    assert_every_message(tmp_path / 'run_recovered')


def test_an_existing_output_is_refused_in_one_line(processes, tmp_path):
    (tmp_path / 'taken').mkdir()
    recorder = processes.start('recorder', '-p', f'output:={tmp_path / "taken"}')
    assert recorder.wait(timeout=30) == 2
    assert Processes.log(recorder).strip().splitlines() == [
        f"recorder: error: parameter 'output': bag '{tmp_path / 'taken'}' exists already; "
        'choose another name or remove it']


def test_ddt_replay_plays_a_whole_bag(timed_bag):
    path, sent = timed_bag
    played = subprocess.run([sys.executable, '-m', 'diff_drive_tracking.cli', 'replay',
                             str(path), '--rate', '10', '--start-delay', '0.2'],
                            capture_output=True, text=True, timeout=60)
    assert played.returncode == 0, played.stderr
    assert f'played {len(sent) + 1} messages of {len(sent) + 1}' in played.stderr


def test_time_stamps_the_recorder_writes_are_its_clock(recorded):
    """Without sim time the log times are wall-clock receive times, in order."""
    path, _, _ = recorded
    times = [t for _, _, t, _ in bag.read_messages(path)]
    assert times == sorted(times)
    assert abs(times[-1] / conv.NANOSECONDS - time.time()) < 600.0


def test_ddt_replay_of_a_missing_bag_says_so_in_one_line(tmp_path):
    played = subprocess.run([str(BIN / 'ddt'), 'replay', str(tmp_path / 'none')],
                            capture_output=True, text=True, timeout=60)
    assert played.returncode == 2
    assert played.stderr.strip().splitlines() == [
        f"ddt replay: error: parameter 'bag': bag '{tmp_path / 'none'}': no such directory"]


def test_a_write_error_stops_recording_without_a_crash(ros_context, tmp_path):
    """A full disk: the recorder says so and stops writing; what was flushed stays."""
    source, (odom_pub,), recorder, executor = recording_in_process(ros_context, tmp_path / 'bag')
    odom_pub.publish(odometry(0))
    spin_until(executor, lambda: recorder.counts.get('/odom') == 1, 'the first message')
    recorder.bag.flush()

    def disk_full(*args):
        raise OSError(28, 'No space left on device')

    recorder.bag.write = disk_full
    odom_pub.publish(odometry(1))
    spin_until(executor, lambda: recorder.bag is None, 'the recorder to give up')
    odom_pub.publish(odometry(2))
    for _ in range(20):
        executor.spin_once(timeout_sec=0.01)   # no exception escapes the callbacks
    recorder.stop()
    assert bag.recover_bag(tmp_path / 'bag').counts == {'/odom': 1}
    recorder.destroy_node()
    source.destroy_node()
