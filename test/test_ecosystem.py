"""At home in a Jazzy workspace: live views, diagnostics, the managed controller, launch files."""

import json
import math
from pathlib import Path
import re
import time
from xml.etree import ElementTree

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from diff_drive_tracking.bags import bag
from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.boundary.scenario_file import find_scenario, load_scenario
from diff_drive_tracking.core.parameters.controller import specs
from diff_drive_tracking.core.trajectories import Circle
from diff_drive_tracking.nodes import recorder, simulator, trajectory_publisher
from diff_drive_tracking.nodes.controller import Controller
from diff_drive_tracking.nodes.lifecycle_controller import LifecycleController
from diff_drive_tracking.nodes.simulator import Simulator
from diff_drive_tracking.nodes.trajectory_publisher import TrajectoryPublisher
from diff_drive_tracking.studies.harness import node_parameters, write_parameter_file
from geometry_msgs.msg import PoseStamped, Twist
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from nav_msgs.msg import Odometry, Path as PathMsg
from node_harness import Harness
from process_harness import Processes
import pytest
from rclpy.executors import SingleThreadedExecutor
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.node import Node
from rclpy.parameter import Parameter
from visualization_msgs.msg import MarkerArray
import yaml

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[1]
CIRCLE = Circle(radius=1.0, period=20.0)
OFFSET = (0.01, -0.02, 0.05)   # the robot's pose minus the reference's [m, m, rad]


def sim_time(**values):
    return [Parameter('use_sim_time', value=True)] + \
        [Parameter(k, value=v) for k, v in values.items()]


def values_of(status):
    return {kv.key: kv.value for kv in status.values}


# --- live views and /diagnostics ---------------------------------------------------------

@pytest.fixture
def viewed(ros_context):
    """Yield a controller tracking a robot off the reference by OFFSET, and what it shows."""
    harness = Harness(ros_context)
    seen = {'pose': [], 'path': [], 'markers': [], 'diagnostics': []}
    for msg_type, topic, key in ((PoseStamped, 'tracking_error/pose', 'pose'),
                                 (PathMsg, 'driven_path', 'path'),
                                 (MarkerArray, 'tracking_markers', 'markers'),
                                 (DiagnosticArray, '/diagnostics', 'diagnostics')):
        harness.create_subscription(msg_type, topic, seen[key].append, 100)
    controller = harness.add(Controller(context=ros_context, parameter_overrides=sim_time(
        control_rate=50.0, visualization_rate=25.0, driven_path_length=3,
        diagnostics_period=0.1)))
    harness.wait_matched(harness.odom_pub)
    harness.wait_matched(harness.ref_accel_pub)
    harness.wait_publishers('cmd_vel', 'tracking_error')
    harness.announce(controller, frame_id='odom')
    clock = controller.get_clock()
    harness.tick(1.0, clock)
    poses = []
    for k in range(15):
        t = 1.0 + 0.02 * k
        ref = harness.publish_reference(CIRCLE, t, t0=1.0)
        pose = (ref.x + OFFSET[0], ref.y + OFFSET[1], ref.heading + OFFSET[2])
        poses.append((t, pose, (ref.x, ref.y)))
        harness.publish_odometry(t, pose, ref.speed, frame_id='odom')
        harness.spin_until(lambda: controller.input_stamps == pytest.approx((t, t)), 'inputs')
        harness.tick(t + 0.02, clock)
    harness.spin_until(lambda: seen['diagnostics'] and seen['path'] and seen['markers'],
                       'the views')
    yield harness, controller, seen, poses
    controller.destroy_node()
    harness.destroy_node()


def test_the_error_goes_out_with_named_fields_in_the_reference_frame(viewed):
    harness, _, seen, poses = viewed
    assert len(seen['pose']) == len(poses)
    last, error = seen['pose'][-1], conv.tracking_error_from_message(harness.errors[-1])
    assert last.header.frame_id == 'odom'
    assert conv.stamp_to_seconds(last.header.stamp) == pytest.approx(poses[-1][0])
    assert last.pose.position.x == pytest.approx(OFFSET[0], abs=1e-9) == error['error_x']
    assert last.pose.position.y == pytest.approx(OFFSET[1], abs=1e-9) == error['error_y']
    assert conv.yaw_from_quaternion(last.pose.orientation) == pytest.approx(OFFSET[2])


def test_the_driven_path_is_bounded_and_the_markers_show_reference_and_error(viewed):
    _, _, seen, poses = viewed
    path = seen['path'][-1]
    assert path.header.frame_id == 'odom' and len(path.poses) == 3
    stamps = [conv.stamp_to_seconds(p.header.stamp) for p in path.poses]
    assert stamps == sorted(stamps) and len(seen['path']) > 3   # the oldest went first
    by_stamp = {round(t, 6): (pose, ref) for t, pose, ref in poses}
    last_pose, last_ref = by_stamp[round(stamps[-1], 6)]
    assert (path.poses[-1].pose.position.x, path.poses[-1].pose.position.y) == \
        pytest.approx(last_pose[:2])
    markers = {m.ns: m for m in seen['markers'][-1].markers}
    assert set(markers) == {'reference', 'error'}
    sphere, arrow = markers['reference'], markers['error']
    assert sphere.type == sphere.SPHERE and sphere.header.frame_id == 'odom'
    assert (sphere.pose.position.x, sphere.pose.position.y) == pytest.approx(last_ref)
    assert arrow.type == arrow.ARROW
    assert [(p.x, p.y) for p in arrow.points] == [pytest.approx(last_pose[:2]),
                                                  pytest.approx(last_ref)]


def test_diagnostics_say_ok_while_tracking_and_error_once_odometry_is_stale(viewed):
    harness, controller, seen, _ = viewed
    status = seen['diagnostics'][-1].status[0]
    values = values_of(status)
    assert status.level == DiagnosticStatus.OK and status.name == 'controller: tracking'
    assert values['status'] == 'TRACKING' and values['reason'] == 'tracking the reference'
    assert float(values['rmse_x']) == pytest.approx(OFFSET[0], rel=1e-4)
    assert float(values['rmse_y']) == pytest.approx(abs(OFFSET[1]), rel=1e-4)
    assert float(values['odometry_age']) <= 0.05 and values['missed_cycles'] == '0'
    # how long its cycles take to compute: a median and a 99th percentile no smaller
    p50, p99 = float(values['cycle_time_p50_ms']), float(values['cycle_time_p99_ms'])
    assert 0.0 < p50 <= p99 < math.inf
    # the odometry stops: beyond input_timeout the status is an error, and says which
    t = 1.3
    count = len(seen['diagnostics'])
    while t < 2.2:
        t = round(t + 0.05, 6)
        harness.tick(t, controller.get_clock())
    harness.spin_until(lambda: len(seen['diagnostics']) > count + 3, 'more diagnostics')
    status = seen['diagnostics'][-1].status[0]
    assert status.level == DiagnosticStatus.ERROR
    assert values_of(status)['status'] == 'STALE_ODOMETRY'
    assert status.message == 'odometry is older than the input timeout'
    assert float(values_of(status)['odometry_age']) > 0.5


def test_diagnostics_warn_while_waiting_for_an_input(ros_context):
    harness = Harness(ros_context)
    seen = []
    harness.create_subscription(DiagnosticArray, '/diagnostics', seen.append, 10)
    controller = harness.add(Controller(context=ros_context, parameter_overrides=sim_time(
        diagnostics_period=0.1)))
    harness.wait_matched(harness.odom_pub)
    for k in range(1, 8):
        harness.tick(1.0 + 0.05 * k, controller.get_clock())
    harness.spin_until(lambda: seen, 'diagnostics')
    status = seen[-1].status[0]
    assert status.level == DiagnosticStatus.WARN
    assert values_of(status)['status'] in ('NO_ODOMETRY', 'NO_TRAJECTORY')
    controller.destroy_node()
    harness.destroy_node()


# --- the shipped RViz and Foxglove configurations ------------------------------------------

def rviz_topics(path: Path):
    """Return every topic an RViz 2 config names (``Topic: {Value: ...}``)."""
    found = []

    def walk(item):
        if isinstance(item, dict):
            topic = item.get('Topic')
            if isinstance(topic, dict) and 'Value' in topic:
                found.append(topic['Value'])
            for value in item.values():
                walk(value)
        elif isinstance(item, list):
            for value in item:
                walk(value)
    walk(yaml.safe_load(path.read_text()))
    return found


def foxglove_topics(path: Path):
    """Return every topic a Foxglove layout names: 3D topics, plot paths, diagnostics."""
    found = []
    for panel in json.loads(path.read_text())['configById'].values():
        found += list(panel.get('topics', {}))
        found += [p['value'].split('.')[0] for p in panel.get('paths', [])]
        if 'topicToRender' in panel:
            found.append(panel['topicToRender'])
    return found


def test_the_rviz_and_foxglove_configs_name_only_topics_the_nodes_publish(ros_context):
    named = set(rviz_topics(ROOT / 'config' / 'diff_drive_tracking.rviz')) | \
        set(foxglove_topics(ROOT / 'config' / 'foxglove_layout.json'))
    assert {'/reference/path', '/driven_path', '/tracking_markers', '/diagnostics',
            '/tracking_error/pose'} <= named
    harness = Harness(ros_context)
    nodes = [harness.add(TrajectoryPublisher(context=ros_context)),
             harness.add(Controller(context=ros_context)),
             harness.add(Simulator(context=ros_context))]

    def published():
        return {topic for topic, _ in harness.get_topic_names_and_types()
                if harness.count_publishers(topic) > 0}
    harness.spin_until(lambda: named <= published(), f'publishers of {sorted(named)}')
    for node in nodes:
        node.destroy_node()
    harness.destroy_node()


# --- the managed controller ----------------------------------------------------------------

class LifecycleClient(Node):
    """Calls a managed node's lifecycle services and listens to its commands."""

    def __init__(self, context, target='controller'):
        super().__init__('lifecycle_client', context=context)
        self.change = self.create_client(ChangeState, f'{target}/change_state')
        self.get = self.create_client(GetState, f'{target}/get_state')
        self.commands = []
        self.create_subscription(Twist, 'cmd_vel', self.commands.append, 100)
        self.executor_ = SingleThreadedExecutor(context=context)
        self.executor_.add_node(self)

    def spin_until(self, condition, what, timeout=30.0, processes=()):
        start = time.monotonic()
        while not condition():
            for process in processes:
                assert process.poll() is None, Processes.log(process)[-2000:]
            assert time.monotonic() - start < timeout, f'timed out waiting for {what}'
            self.executor_.spin_once(timeout_sec=0.05)

    def spin_for(self, seconds):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor_.spin_once(timeout_sec=0.05)

    # A loaded machine can lose a service's response: the server answers before its
    # response writer has matched the client's reader (rmw_fastrtps#842, open on Jazzy;
    # seen here once as no get_state answer in 30 s). So a call waits ANSWER_WITHIN, a
    # get_state is asked again, and a transition without an answer is judged by the state.
    ANSWER_WITHIN = 8.0    # [s]
    TARGET = {Transition.TRANSITION_CONFIGURE: State.PRIMARY_STATE_INACTIVE,
              Transition.TRANSITION_ACTIVATE: State.PRIMARY_STATE_ACTIVE,
              Transition.TRANSITION_DEACTIVATE: State.PRIMARY_STATE_INACTIVE,
              Transition.TRANSITION_CLEANUP: State.PRIMARY_STATE_UNCONFIGURED,
              Transition.TRANSITION_UNCONFIGURED_SHUTDOWN: State.PRIMARY_STATE_FINALIZED}

    def call(self, client, request):
        """Return the answer, or None when none came within ANSWER_WITHIN."""
        assert client.wait_for_service(timeout_sec=30.0), f'no {client.srv_name}'
        future = client.call_async(request)
        deadline = time.monotonic() + self.ANSWER_WITHIN
        while not future.done() and time.monotonic() < deadline:
            self.executor_.spin_once(timeout_sec=0.05)
        if not future.done():
            client.remove_pending_request(future)
            return None
        return future.result()

    def transition(self, transition_id) -> bool:
        answer = self.call(self.change, ChangeState.Request(
            transition=Transition(id=transition_id)))
        if answer is None:      # lost: did it take place?
            return self.state() == self.TARGET[transition_id]
        return answer.success

    def state(self) -> int:
        for _ in range(4):      # asking again changes nothing
            answer = self.call(self.get, GetState.Request())
            if answer is not None:
                return answer.current_state.id
        raise AssertionError('no get_state answer in 4 tries')


@pytest.fixture
def processes(tmp_path):
    started = Processes(tmp_path)
    yield started
    started.stop_all()


@pytest.mark.slow
def test_the_lifecycle_controller_tracks_only_when_active(processes, ros_context, tmp_path):
    """configure: topics, no commands; activate: tracking; deactivate: one zero, quiet."""
    params = write_parameter_file(tmp_path / 'rt.yaml', node_parameters(
        find_scenario('paper_circle'), load_scenario('paper_circle'), lockstep=False))
    started = [processes.start(name, '--params-file', str(params))
               for name in ('trajectory_publisher', 'simulator')]
    managed = processes.start('lifecycle_controller', '--params-file', str(params))
    started.append(managed)
    client = LifecycleClient(ros_context)
    assert client.state() == State.PRIMARY_STATE_UNCONFIGURED
    assert client.count_subscribers('odom') == 0   # nothing is built before configure
    assert client.transition(Transition.TRANSITION_CONFIGURE)
    assert client.state() == State.PRIMARY_STATE_INACTIVE
    client.spin_until(lambda: client.count_subscribers('odom') >= 1, 'the odom subscription')
    client.spin_for(1.5)
    assert client.commands == [], 'an inactive controller commanded'
    assert client.transition(Transition.TRANSITION_ACTIVATE)
    # either way: activated seconds after the reference began, the paper's law may track
    # the circle driving backwards (see test_processes' final-zero test)
    client.spin_until(lambda: client.commands and abs(client.commands[-1].linear.x) > 0.1,
                      'a moving command', processes=started)
    assert client.transition(Transition.TRANSITION_DEACTIVATE)
    client.spin_for(0.3)
    count = len(client.commands)
    assert conv.twist_from_command(client.commands[-1]) == (0.0, 0.0)
    client.spin_for(1.0)
    assert len(client.commands) == count, 'an inactive controller went on commanding'
    assert client.transition(Transition.TRANSITION_CLEANUP)
    assert client.state() == State.PRIMARY_STATE_UNCONFIGURED
    client.spin_until(lambda: client.count_subscribers('odom') == 0, 'odom released')
    assert client.transition(Transition.TRANSITION_UNCONFIGURED_SHUTDOWN)
    assert client.state() == State.PRIMARY_STATE_FINALIZED
    assert processes.stop(managed) == 0
    assert 'Traceback' not in Processes.log(managed)
    client.destroy_node()


def test_callbacks_that_run_after_cleanup_do_nothing(ros_context):
    """An event queued before cleanup: its callback must not end the executor."""
    from rclpy.serialization import serialize_message
    node = LifecycleController(context=ros_context, parameter_overrides=[
        Parameter('use_sim_time', value=True), Parameter('trigger', value='timer')])
    try:
        before = set(node.subscriptions), set(node.timers)
        assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS
        assert node.trigger_activate() == TransitionCallbackReturn.SUCCESS
        subscriptions = [s for s in node.subscriptions if s not in before[0]]
        timers = [t for t in node.timers if t not in before[1]]
        assert {s.topic_name for s in subscriptions} == {
            '/odom', '/reference/odom', '/reference/accel', '/reference/path'}
        assert len(timers) >= 3
        assert node.trigger_deactivate() == TransitionCallbackReturn.SUCCESS
        assert node.trigger_cleanup() == TransitionCallbackReturn.SUCCESS
        for subscription in subscriptions:
            msg = subscription.msg_type()
            subscription.callback(serialize_message(msg) if subscription.raw else msg)
        for timer in timers:
            timer.callback()
        assert node.trigger_configure() == TransitionCallbackReturn.SUCCESS   # still usable
    finally:
        node.destroy_node()


def test_a_destroyed_managed_controller_leaves_no_service_behind(ros_context):
    """Destroyed in a script, it must not go on being found under controller/get_state."""
    node = LifecycleController(context=ros_context)
    observer = Node('observer', context=ros_context)

    def lifecycle_services():
        return [name for name, types in observer.get_service_names_and_types()
                if name.startswith('/controller/') and types[0].startswith('lifecycle_msgs/')]

    deadline = time.monotonic() + 10.0
    while len(lifecycle_services()) < 5:
        assert time.monotonic() < deadline, lifecycle_services()
        time.sleep(0.05)
    node.destroy_node()   # the object lives on in this frame, as in a script
    while lifecycle_services() or 'controller' in observer.get_node_names():
        assert time.monotonic() < deadline, lifecycle_services()
        time.sleep(0.05)
    observer.destroy_node()


@pytest.mark.slow
def test_configure_refuses_a_bad_parameter_and_says_why(processes, ros_context):
    managed = processes.start('lifecycle_controller', '-p', 'k1:=-1.0', '-p',
                              'max_linear_speed:=fast')
    client = LifecycleClient(ros_context)
    assert client.state() == State.PRIMARY_STATE_UNCONFIGURED   # it starts, unconfigured
    assert not client.transition(Transition.TRANSITION_CONFIGURE)
    assert client.state() == State.PRIMARY_STATE_UNCONFIGURED
    assert processes.stop(managed) == 0
    log = Processes.log(managed)
    assert 'configure refused: parameter ' in log and 'Traceback' not in log
    client.destroy_node()


# --- launch files ---------------------------------------------------------------------------

LAUNCH_FILES = sorted((ROOT / 'launch').glob('*.launch.xml'))
NODE_SPECS = {'controller': specs(), 'lifecycle_controller': specs(),
              'trajectory_publisher': trajectory_publisher.SPECS, 'simulator': simulator.SPECS,
              'recorder': recorder.SPECS}
SHARE = '$(find-pkg-share diff_drive_tracking)/'


def console_scripts():
    text = (ROOT / 'setup.py').read_text()
    return set(re.findall(r"'(\w+) = diff_drive_tracking\.", text))


def installed(relative: str) -> bool:
    """Return whether setup.py installs the source file ``relative`` into share/."""
    text = (ROOT / 'setup.py').read_text()
    folder, _, name = relative.rpartition('/')
    patterns = re.findall(rf"glob\('({re.escape(folder)}/[^']+)'\)", text)
    return any(Path(name).match(Path(p).name) for p in patterns)


def declared_args(path: Path):
    return {arg.get('name') for arg in ElementTree.parse(path).getroot().iter('arg')
            if arg.get('default') is not None or arg.get('value') is None}


def test_there_are_a_robot_and_a_simulation_launch_file():
    assert [p.name for p in LAUNCH_FILES] == ['robot.launch.xml', 'simulation.launch.xml']
    for path in LAUNCH_FILES:
        assert {'namespace', 'use_sim_time', 'cmd_vel_stamped', 'params_file'} <= \
            declared_args(path), path.name


@pytest.mark.parametrize('path', LAUNCH_FILES, ids=lambda p: p.name)
def test_a_launch_file_names_only_what_exists(path):
    root = ElementTree.parse(path).getroot()   # it parses
    assert root.tag == 'launch'
    text = path.read_text()
    declared = declared_args(path)
    used = set(re.findall(r'\$\(var (\w+)\)', text))
    assert used <= declared, f'undeclared arguments: {used - declared}'
    for relative in re.findall(re.escape(SHARE) + r'([\w/.]+)', text):
        assert (ROOT / relative).is_file() and installed(relative), relative
    scripts = console_scripts()
    for node in root.iter('node'):
        assert node.get('pkg') == 'diff_drive_tracking' and node.get('exec') in scripts
        names = {spec.name for spec in NODE_SPECS[node.get('exec')]} | {'use_sim_time'}
        for param in node.iter('param'):
            assert param.get('from') or param.get('name') in names, \
                (node.get('exec'), param.get('name'))
    for include in root.iter('include'):
        target = ROOT / include.get('file').replace(SHARE, '')
        given = {arg.get('name') for arg in include.iter('arg')}
        assert given <= declared_args(target), given - declared_args(target)


# --- bags as rosbag2 writes them -----------------------------------------------------------

def test_a_bag_names_jazzy_and_each_channel_carries_the_type_hash_rclpy_reports(
        ros_context, tmp_path):
    from mcap.reader import make_reader
    from rclpy.serialization import serialize_message
    node = Node('hash_probe', context=ros_context)
    types = {'/odom': Odometry, '/tracking_error/pose': PoseStamped, '/cmd_vel': Twist}
    hashes = {}
    for topic, msg_type in types.items():
        node.create_publisher(msg_type, topic, 1)
        info, = node.get_publishers_info_by_topic(topic)
        hashes[topic] = str(info.topic_type_hash)
    assert all(h.startswith('RIHS01_') for h in hashes.values())
    path = tmp_path / 'hashed'
    with bag.BagWriter(path) as writer:
        for topic, msg_type in types.items():
            writer.add_topic(topic, bag.type_name(msg_type))
            writer.write(topic, 1, serialize_message(msg_type()))
    metadata = yaml.safe_load((path / 'metadata.yaml').read_text())
    assert metadata['rosbag2_bagfile_information']['ros_distro'] == 'jazzy'
    with next(path.glob('*.mcap')).open('rb') as stream:
        channels = make_reader(stream).get_summary().channels.values()
    assert {c.topic: c.metadata['topic_type_hash'] for c in channels} == hashes
    assert all(c.metadata['offered_qos_profiles'] == '[]' for c in channels)
    assert len(list(bag.read_messages(path, list(types)))) == 3   # and it reads back
    node.destroy_node()


# --- a recorder started by hand for a lockstep run -----------------------------------------

def test_a_lockstep_simulator_waits_for_a_recorder_named_in_lockstep_wait_for(
        ros_context, tmp_path):
    """No audience arithmetic: the recorder is named, and its bag holds every step."""
    from diff_drive_tracking.boundary.scenario_file import write_variant
    from diff_drive_tracking.nodes.recorder import Recorder
    from diff_drive_tracking.studies.experiment import STEP_TOPICS
    short = write_variant('circle_undisturbed', tmp_path, file_name='short.yaml')
    data = yaml.safe_load(short.read_text())
    data['duration'] = 2.0
    short.write_text(yaml.safe_dump(data))
    scenario = load_scenario(short)
    values = node_parameters(short, scenario, lockstep=True)   # counts no recorder
    values['simulator'].update(lockstep_wait_for=['recorder'], lockstep_settle=0.1)
    recorder = Recorder(context=ros_context, parameter_overrides=[
        Parameter('output', value=str(tmp_path / 'bag')), Parameter('use_sim_time', value=True),
        Parameter('subscribe_last', value=['odom'])])
    nodes = [TrajectoryPublisher(context=ros_context, parameter_overrides=[
                 Parameter(k, value=v) for k, v in values['trajectory_publisher'].items()]),
             Controller(context=ros_context, parameter_overrides=[
                 Parameter(k, value=v) for k, v in values['controller'].items()]),
             recorder]
    simulator = Simulator(context=ros_context, parameter_overrides=[
        Parameter(k, value=v) for k, v in values['simulator'].items()])
    nodes.append(simulator)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in nodes:
        executor.add_node(node)
    deadline = time.monotonic() + 60.0
    steps = int(round(scenario.duration * scenario.control_rate)) + 1
    while not (simulator.finished and recorder.counts.get('/cmd_vel', 0) >= steps):
        assert time.monotonic() < deadline, f'the run did not finish: {recorder.counts}'
        executor.spin_once(timeout_sec=0.05)
    for _ in range(40):
        executor.spin_once(timeout_sec=0.01)
    recorder.stop()
    info = bag.bag_info(tmp_path / 'bag')
    for topic in STEP_TOPICS:
        assert info.topics[topic].count == steps, (topic, info.topics[topic].count)
    for node in nodes:
        node.destroy_node()
