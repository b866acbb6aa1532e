"""
Property-based fuzzing of every input of the controller, with hypothesis.

Each input the controller takes (odometry, the reference stream, the reference Path, a
plan, a localization pose, /clock, and the raw bytes of its raw subscriptions) is drawn
with arbitrary finite and non-finite floats, huge and tiny stamps, zero and non-unit
quaternions, empty and long paths with repeated and reversed stamps, and any frame. The
inputs go

- to the core (:class:`Tracker` and :class:`PlanFollower`, through the one conversion
  module, as the node hands them over), and
- to a running controller node, by calling its subscriptions' own callbacks with the
  message (or its bytes), then its control timer, within a bounded number of examples.

Both hold when nothing raises (the node: no callback failed), and every command is finite
and within the limits. The examples are derandomized (the same in every run) and their
counts, in :data:`EXAMPLES`, add up to more than 10 000 (``make fuzz``; ``make test``
runs a fifth of each).
"""

import math
import os

from diff_drive_tracking.boundary import conversions as conv
from diff_drive_tracking.core.estimation import EstimatorConfig
from diff_drive_tracking.core.laws import ControllerConfig, Law, MeasuredState
from diff_drive_tracking.core.model import Pose2D, Twist2D
from diff_drive_tracking.core.plan import PlanFollower
from diff_drive_tracking.core.supervision import Status
from diff_drive_tracking.core.tracker import Odometry, Tracker
from diff_drive_tracking.core.trajectories import Circle
from hypothesis import given, HealthCheck, settings, strategies as st
import pytest

CIRCLE = Circle(radius=1.0, period=20.0)
PERIOD = 0.02

# examples per input (the node's are bounded: each runs real callbacks and a cycle)
EXAMPLES = {
    'core: tracker states': 1500,
    'core: odometry messages': 1000,
    'core: plans': 500,
    'node: odometry': 1200,
    'node: reference stream': 1000,
    'node: reference path': 600,
    'node: plan': 400,
    'node: localization': 800,
    'node: /clock': 1500,
    'node: raw bytes': 1500,
}


# `make test` runs a fifth of each count (about 2000 examples, half a minute); `make fuzz`
# (and CI) runs them all: DDT_FUZZ=full
FULL = os.environ.get('DDT_FUZZ', '') == 'full'
SHARE = 1.0 if FULL else 0.2


def examples(name):
    """Return the examples of one input in this run."""
    return max(1, int(EXAMPLES[name] * SHARE))


def fuzz(name):
    """Return the hypothesis settings of one input (derandomized, no database)."""
    return settings(max_examples=examples(name), deadline=None, derandomize=True,
                    database=None, suppress_health_check=list(HealthCheck))


def test_the_fuzzing_runs_more_than_ten_thousand_examples():
    assert sum(EXAMPLES.values()) >= 10_000
    assert sum(map(examples, EXAMPLES)) == (sum(EXAMPLES.values()) if FULL else 2000)


# --- strategies ---------------------------------------------------------------------------

SPECIAL = [0.0, -0.0, 1e-300, 5e-324, 1e308, -1e308, math.inf, -math.inf, math.nan]
any_float = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from(SPECIAL),
                      st.floats(-10.0, 10.0))
frames = st.one_of(st.sampled_from(['odom', 'map', '', 'base_link', '/odom']),
                   st.text(max_size=12))
seconds = st.one_of(st.integers(-2 ** 31, 2 ** 31 - 1), st.integers(0, 40))
nanoseconds = st.one_of(st.integers(0, 2 ** 32 - 1), st.sampled_from([0, 999_999_999]))


@st.composite
def quaternions(draw):
    kind = draw(st.sampled_from(['unit', 'zero', 'scaled', 'any']))
    if kind == 'any':
        return tuple(draw(any_float) for _ in range(4))
    if kind == 'zero':
        return (0.0, 0.0, 0.0, 0.0)
    yaw = draw(st.floats(-10.0, 10.0))
    scale = draw(st.floats(0.0, 3.0)) if kind == 'scaled' else 1.0
    return (0.0, 0.0, scale * math.sin(yaw / 2.0), scale * math.cos(yaw / 2.0))


def fill_header(header, sec, nanosec, frame):
    header.stamp.sec, header.stamp.nanosec, header.frame_id = sec, nanosec, frame


def fill_orientation(q, values):
    q.x, q.y, q.z, q.w = values


@st.composite
def odometry_messages(draw):
    from nav_msgs.msg import Odometry as OdometryMsg
    msg = OdometryMsg()
    fill_header(msg.header, draw(seconds), draw(nanoseconds), draw(frames))
    msg.child_frame_id = draw(frames)
    p = msg.pose.pose.position
    p.x, p.y, p.z = draw(any_float), draw(any_float), draw(any_float)
    fill_orientation(msg.pose.pose.orientation, draw(quaternions()))
    msg.twist.twist.linear.x, msg.twist.twist.angular.z = draw(any_float), draw(any_float)
    msg.pose.covariance = draw(covariances())
    msg.twist.covariance = draw(covariances())
    return msg


@st.composite
def covariances(draw):
    """Return a 6x6 covariance, row-major: none, a diagonal of any values, or all NaN."""
    kind = draw(st.sampled_from(['zero', 'diagonal', 'nan']))
    values = [math.nan if kind == 'nan' else 0.0] * 36
    if kind == 'diagonal':
        for i in draw(st.lists(st.sampled_from([0, 7, 35]), max_size=3)):
            values[i] = draw(any_float)
    return values


@st.composite
def accel_messages(draw, stamp=None):
    from geometry_msgs.msg import AccelStamped
    msg = AccelStamped()
    sec, nanosec = stamp if stamp is not None else (draw(seconds), draw(nanoseconds))
    fill_header(msg.header, sec, nanosec, draw(frames))
    msg.accel.linear.x, msg.accel.linear.y = draw(any_float), draw(any_float)
    msg.accel.angular.z = draw(any_float)
    return msg


@st.composite
def fix_messages(draw):
    from geometry_msgs.msg import PoseWithCovarianceStamped
    msg = PoseWithCovarianceStamped()
    fill_header(msg.header, draw(seconds), draw(nanoseconds), draw(frames))
    p = msg.pose.pose.position
    p.x, p.y = draw(any_float), draw(any_float)
    fill_orientation(msg.pose.pose.orientation, draw(quaternions()))
    msg.pose.covariance = draw(covariances())
    return msg


@st.composite
def path_messages(draw, max_poses=300):
    """
    Return a Path: a few poses of any values, or a long smooth one with a few bad values.

    Its stamps are all zero (an untimed plan), increasing, repeated, reversed or any.
    """
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path
    msg = Path()
    fill_header(msg.header, draw(seconds), draw(nanoseconds), draw(frames))
    short = draw(st.booleans())
    count = draw(st.integers(0, 6) if short else st.integers(7, max_poses))
    order = draw(st.sampled_from(['zero', 'increasing', 'repeated', 'reversed', 'any']))
    start = draw(st.integers(0, 100))
    step = draw(st.sampled_from([1, 50_000_000, 1_000_000_000]))
    bad = {} if short else dict(draw(st.lists(st.tuples(st.integers(0, count - 1), any_float),
                                              max_size=3)))
    for i in range(count):
        pose = PoseStamped()
        if order == 'zero':
            stamp_ns = 0
        elif order == 'increasing':
            stamp_ns = start * 10 ** 9 + i * step
        elif order == 'repeated':
            stamp_ns = start * 10 ** 9 + (i // 2) * step
        elif order == 'reversed':
            stamp_ns = start * 10 ** 9 + (count - i) * step
        else:
            stamp_ns = draw(st.integers(0, 2 ** 40))
        conv.fill_stamp(pose.header.stamp, stamp_ns)
        pose.header.frame_id = msg.header.frame_id
        position = pose.pose.position
        if short:
            position.x, position.y = draw(any_float), draw(any_float)
            fill_orientation(pose.pose.orientation, draw(quaternions()))
        else:       # a plausible curve, now and then a bad value in it
            position.x, position.y = bad.get(i, 0.05 * i), 0.2 * math.sin(0.05 * i)
            conv.fill_quaternion(pose.pose.orientation, 0.2 * math.cos(0.05 * i))
        msg.poses.append(pose)
    return msg


# --- the core ------------------------------------------------------------------------------

CONFIGS = [ControllerConfig(law=law, estimator=EstimatorConfig(speed_source=speed,
                                                               pose_source=pose,
                                                               latency_compensation=lat),
                            integral_time=4.0, saturation='curvature', turn_gain=5.0,
                            direction='reference')
           for law in Law
           for speed, pose, lat in (('estimate', 'odometry', True),
                                    ('odometry', 'odometry', False),
                                    ('commanded', 'localization', True))]


def assert_bounded(command, config):
    v, omega = command
    assert math.isfinite(v) and math.isfinite(omega), command
    assert abs(v) <= config.max_linear_speed + 1e-9, command
    assert abs(omega) <= config.max_angular_speed + 1e-9, command


def good_odometry(t):
    ref = CIRCLE.sample(t - 0.3)
    return Odometry(t, MeasuredState(Pose2D(float(ref.x), float(ref.y), float(ref.heading)),
                                     float(ref.speed)), float(ref.angular_rate))


finite_time = st.floats(-1e12, 1e12, allow_nan=False)


@fuzz('core: tracker states')
@given(config=st.sampled_from(CONFIGS),
       events=st.lists(st.tuples(st.sampled_from(['odometry', 'fix', 'cycle', 'good']),
                                 any_float, any_float, any_float, any_float, finite_time),
                       min_size=1, max_size=8))
def test_the_tracker_takes_any_state_and_commands_within_the_limits(config, events):
    tracker = Tracker(config, PERIOD, 0.5)
    t, odometry = 1.0, None
    for kind, x, y, theta, v, stamp in events:
        t = round(t + PERIOD, 6)
        if kind == 'odometry':
            odometry = Odometry(stamp, MeasuredState(Pose2D(x, y, theta), v), theta)
            tracker.observe_odometry(odometry)
        elif kind == 'fix':
            tracker.observe_fix(stamp, Pose2D(x, y, theta), (v, v, v))
        elif kind == 'good':
            odometry = good_odometry(t)
            tracker.observe_fix(t, odometry.state.pose)
        out = tracker.step(t, odometry, [CIRCLE.sample(t)], None, dt=PERIOD)
        assert_bounded(out.command, config)


@pytest.mark.ros
@fuzz('core: odometry messages')
@given(config=st.sampled_from(CONFIGS), msgs=st.lists(odometry_messages(), min_size=1, max_size=2))
def test_any_odometry_message_is_refused_or_tracked_within_the_limits(config, msgs):
    """What the node does with an Odometry message, without the node: convert, then step."""
    tracker = Tracker(config, PERIOD, 0.5)
    t = 1.0
    for msg in msgs:
        t = round(t + PERIOD, 6)
        try:
            pose, twist = conv.pose_from_odometry(msg), conv.twist_from_odometry(msg)
        except conv.MessageError:
            continue        # refused, as the node refuses it
        odometry = Odometry(conv.header_stamp_nanoseconds(msg) / conv.NANOSECONDS,
                            MeasuredState(pose, twist.v), twist.omega,
                            conv.pose_variance_from_odometry(msg),
                            conv.twist_variance_from_odometry(msg))
        tracker.observe_odometry(odometry)
        tracker.observe_fix(odometry.stamp, pose)
        out = tracker.step(t, odometry, [CIRCLE.sample(t)], None, dt=PERIOD)
        assert_bounded(out.command, config)


@pytest.mark.ros
@fuzz('core: plans')
@given(config=st.sampled_from(CONFIGS[:6]),
       plans=st.lists(path_messages(), min_size=1, max_size=3), speed=any_float)
def test_any_plan_is_refused_or_followed_within_the_limits(config, plans, speed):
    """A plan as the node takes it: points from the Path, then the follower, then steps."""
    follower, tracker = PlanFollower(), Tracker(config, PERIOD, 0.5)
    t = 1.0
    for msg in plans:
        try:
            follower.receive(conv.points_from_path(msg), t,
                             speed if math.isfinite(speed) else 0.0)
        except (conv.MessageError, ValueError, ArithmeticError):
            continue        # refused, as the node refuses it (the old plan stays)
        if not follower.active:
            continue
        start, end = follower.span
        for k in range(5):
            t = round(t + PERIOD, 6)
            odometry = good_odometry(t)
            out = tracker.step(t, odometry, [], end, dt=PERIOD, start_time=start,
                               reference_fn=follower.sample)
            assert_bounded(out.command, config)


# --- the node -----------------------------------------------------------------------------

class NodeUnderFuzz:
    """A controller whose callbacks are called directly, its commands kept as published."""

    def __init__(self, context, **values):
        from diff_drive_tracking.nodes.controller import Controller
        from rclpy.parameter import Parameter
        overrides = [Parameter('use_sim_time', value=True)] + [
            Parameter(name, value=value) for name, value in values.items()]
        self.node = Controller(context=context, parameter_overrides=overrides)
        self.commands = []
        publish = self.node._cmd_pub.publish

        def kept(msg):
            self.commands.append((msg.linear.x, msg.angular.z))
            publish(msg)

        self.node._cmd_pub.publish = kept
        self.by_topic = {s.topic_name: s for s in self.node.subscriptions}
        self.timer = self._control_timer()
        self.t = 1.0
        self.clock(self.t)
        self.path(0.0, 1e5)

    def _control_timer(self):
        period = 1.0 / self.node.settings.control_rate
        return next(timer for timer in self.node.timers
                    if abs(timer.timer_period_ns - period * 1e9) < 1.0)

    def deliver(self, topic, msg):
        """Call the subscription's callback as the executor would (bytes if it is raw)."""
        from rclpy.serialization import serialize_message
        subscription = self.by_topic[topic]
        subscription.callback(serialize_message(msg) if subscription.raw and
                              not isinstance(msg, bytes) else msg)

    def clock(self, seconds):
        from rosgraph_msgs.msg import Clock
        msg = Clock()
        conv.fill_clock(msg, conv.seconds_to_nanoseconds(seconds))
        self.deliver('/clock', msg)

    def path(self, start, end):
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import Path
        msg = Path()
        msg.header.frame_id = 'odom'
        for t in (start, end):
            pose = PoseStamped()
            conv.fill_stamp(pose.header.stamp, conv.seconds_to_nanoseconds(t))
            msg.poses.append(pose)
        self.deliver('/reference/path', msg)

    def good_inputs(self):
        """Deliver the reference and the odometry of now, the robot on the circle."""
        from geometry_msgs.msg import AccelStamped
        from nav_msgs.msg import Odometry as OdometryMsg
        odom, accel = OdometryMsg(), AccelStamped()
        stamp_ns = conv.seconds_to_nanoseconds(self.t)
        conv.fill_reference(odom, accel, CIRCLE.sample(self.t), stamp_ns=stamp_ns,
                            frame_id='odom', child_frame_id='base_link')
        self.deliver('/reference/odom', odom)
        self.deliver('/reference/accel', accel)
        robot = good_odometry(self.t)
        msg = OdometryMsg()
        conv.fill_odometry(msg, stamp_ns=stamp_ns, frame_id='odom',
                           child_frame_id='base_link', pose=robot.state.pose,
                           twist=Twist2D(robot.state.v, robot.omega))
        self.deliver('/odom', msg)

    def period(self, *fuzzed):
        """One period: the good inputs, the fuzzed ones, the control cycle."""
        self.t = round(self.t + PERIOD, 6)
        self.clock(self.t)
        self.good_inputs()
        for topic, msg in fuzzed:
            self.deliver(topic, msg)
        self.timer.callback()

    def check(self):
        node = self.node
        assert not node.failed, node._failure
        law = node.settings.law
        for v, omega in self.commands:
            assert math.isfinite(v) and math.isfinite(omega), (v, omega)
            assert abs(v) <= law.max_linear_speed + 1e-9 and \
                abs(omega) <= law.max_angular_speed + 1e-9, (v, omega)
        self.commands.clear()


@pytest.fixture(scope='module')
def module_context():
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.try_shutdown(context=context)


@pytest.fixture(scope='module')
def stream_node(module_context):
    rig = NodeUnderFuzz(module_context)
    for _ in range(10):
        rig.period()
    assert rig.node.status is Status.TRACKING
    yield rig
    rig.node.destroy_node()


@pytest.fixture(scope='module')
def localized_node(module_context):
    rig = NodeUnderFuzz(module_context, pose_source='localization')
    yield rig
    rig.node.destroy_node()


@pytest.fixture(scope='module')
def path_node(module_context):
    rig = NodeUnderFuzz(module_context, reference_source='path')
    yield rig
    rig.node.destroy_node()


@pytest.mark.ros
@fuzz('node: odometry')
@given(msgs=st.lists(odometry_messages(), min_size=1, max_size=2))
def test_the_node_takes_any_odometry(stream_node, msgs):
    stream_node.period(*(('/odom', msg) for msg in msgs))
    stream_node.check()


@pytest.mark.ros
@fuzz('node: reference stream')
@given(odom=odometry_messages(), data=st.data())
def test_the_node_takes_any_reference_stream(stream_node, odom, data):
    stamp = (odom.header.stamp.sec, odom.header.stamp.nanosec)
    paired = data.draw(st.booleans())
    accel = data.draw(accel_messages(stamp if paired else None))
    stream_node.period(('/reference/odom', odom), ('/reference/accel', accel))
    stream_node.check()


@pytest.mark.ros
@fuzz('node: reference path')
@given(path=path_messages(max_poses=50))
def test_the_node_takes_any_reference_path(stream_node, path):
    stream_node.period(('/reference/path', path))
    stream_node.check()
    stream_node.path(0.0, 1e5)       # the usual Path again, for the next example


@pytest.mark.ros
@fuzz('node: plan')
@given(path=path_messages())
def test_the_node_takes_any_plan(path_node, path):
    path_node.period(('/plan', path))
    path_node.check()


@pytest.mark.ros
@fuzz('node: localization')
@given(fixes=st.lists(fix_messages(), min_size=1, max_size=2))
def test_the_node_takes_any_localization(localized_node, fixes):
    localized_node.period(*(('/localization', fix) for fix in fixes))
    localized_node.check()


@pytest.mark.ros
@fuzz('node: /clock')
@given(sec=seconds, nanosec=st.integers(0, 2 ** 32 - 1), back=st.booleans())
def test_the_node_takes_any_clock(stream_node, sec, nanosec, back):
    from rosgraph_msgs.msg import Clock
    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = sec, nanosec
    stream_node.deliver('/clock', msg)
    stream_node.timer.callback()
    if back:
        stream_node.t = 1.0       # the clock starts again from the beginning
    stream_node.period()
    stream_node.check()


@pytest.mark.ros
@fuzz('node: raw bytes')
@given(topic=st.sampled_from(['/odom', '/reference/odom', '/reference/accel']),
       data=st.data())
def test_the_node_takes_any_bytes_on_its_raw_subscriptions(stream_node, topic, data):
    from rclpy.serialization import serialize_message
    if data.draw(st.booleans()):
        raw = data.draw(st.binary(max_size=400))
    else:       # a real message with some of its bytes changed, or cut short
        msg = data.draw(odometry_messages() if topic != '/reference/accel'
                        else accel_messages())
        raw = bytearray(serialize_message(msg))
        for _ in range(data.draw(st.integers(1, 8))):
            raw[data.draw(st.integers(0, len(raw) - 1))] = data.draw(st.integers(0, 255))
        raw = bytes(raw[:data.draw(st.integers(0, len(raw)))])
    stream_node.period((topic, raw))
    stream_node.check()


@pytest.mark.ros
def test_after_the_fuzz_the_node_tracks_again(stream_node):
    """Run after the node's fuzz tests: good inputs alone bring it back to tracking."""
    for _ in range(30):
        stream_node.period()
    stream_node.check()
    assert stream_node.node.status is Status.TRACKING, stream_node.node.status
