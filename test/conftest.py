"""Test session set-up: a private ROS log directory and a quiet ROS domain of its own."""

import gc
import importlib.util
import os
import sys
import tempfile
import time

# rclpy needs a writable log directory; keep ROS logs out of the user's home.
os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='ddt_ros_log_'))

MAX_DOMAIN_ID = 101      # the highest domain whose ports Fast DDS can open on Linux
PROBE_SECONDS = 1.5      # how long a domain must stay silent to count as free
PROBE_ATTEMPTS = 12


def heard_nodes(domains, seconds=PROBE_SECONDS):
    """Return the ROS nodes heard on any of ``domains`` within ``seconds`` (one probe each)."""
    import rclpy
    from rclpy.node import Node
    probes = []
    try:
        for domain in domains:
            # a name of its own per probe: two nodes of one name in a process share a rosout
            # publisher, and rcl warns of that
            name = f'ddt_domain_probe_{domain}'
            context = rclpy.Context()
            rclpy.init(args=['--ros-args', '--log-level', f'{name}:=fatal'], context=context,
                       domain_id=domain)
            probes.append((context, Node(name, context=context)))
        deadline = time.monotonic() + seconds
        while True:
            heard = [(name, namespace) for _, node in probes
                     for name, namespace in node.get_node_names_and_namespaces()
                     if not name.startswith('ddt_domain_probe')]
            if heard or time.monotonic() >= deadline:
                return heard
            time.sleep(0.05)
    finally:
        for context, node in probes:
            node.destroy_node()
            rclpy.try_shutdown(context=context)


def quiet_domain(first):
    """
    Return a domain d from ``first`` on where neither d nor d + 1 has a ROS node.

    The session's nodes publish ``cmd_vel``, ``odom`` and ``/clock`` under the usual names
    and wait for subscribers by count; a foreign graph on the same domain (another test
    session, a benchmark, a robot) answers those counts and feeds them its messages. The
    experiment's second worker takes d + 1, so both are probed.
    """
    domain = first
    for _ in range(PROBE_ATTEMPTS):
        pair = (domain, domain + 1 if domain < MAX_DOMAIN_ID else 0)
        heard = heard_nodes(pair)
        if not heard:
            return domain
        print(f'conftest: domains {pair} are in use ({len(heard)} nodes heard), trying others',
              file=sys.stderr)
        domain = (domain + 2) % MAX_DOMAIN_ID
    print(f'conftest: no quiet domain found; using {domain}', file=sys.stderr)
    return domain


def first_domain():
    """
    Return the first domain to probe for this test process.

    A session of its own starts from its process id. The workers of one ``pytest -n N``
    session (pytest-xdist) start from their session's (their parent's) process id, two
    domains apart each (a worker takes d and d + 1), so that they never share a graph.
    """
    worker = os.environ.get('PYTEST_XDIST_WORKER', '')
    if worker.startswith('gw') and worker[2:].isdigit():
        return 1 + (os.getppid() + 2 * int(worker[2:])) % (MAX_DOMAIN_ID - 1)
    return 1 + os.getpid() % (MAX_DOMAIN_ID - 1)


# Never the inherited ROS_DOMAIN_ID: the tests command robots, and a user's domain may hold
# a real one. DDT_TEST_DOMAIN_ID pins the session's domain without a probe.
# Discovery stays on this machine for the same reason.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
if os.environ.get('DDT_TEST_DOMAIN_ID'):
    os.environ['ROS_DOMAIN_ID'] = os.environ['DDT_TEST_DOMAIN_ID']
elif importlib.util.find_spec('rclpy') is not None:   # not in the compat run, without ROS
    os.environ['ROS_DOMAIN_ID'] = str(quiet_domain(first_domain()))


import pytest  # noqa: E402

ROS_AVAILABLE = importlib.util.find_spec('rclpy') is not None


def marked_ros(path):
    """Return whether the test module at ``path`` carries the ``ros`` mark as a whole."""
    import ast
    tree = ast.parse(path.read_text(), filename=str(path))
    for statement in tree.body:
        if (isinstance(statement, ast.Assign) and
                any(getattr(target, 'id', None) == 'pytestmark' for target in statement.targets)):
            return 'mark.ros' in ast.unparse(statement.value)
    return False


def pytest_ignore_collect(collection_path, config):
    """
    Leave out a module marked ``ros`` as a whole where its tests are not run.

    Such a module imports the ROS stack (rclpy, the bag or lint tools) when it is collected:
    without ROS (the compat run) its import would fail, and under ``-m "not ros"`` every one
    of its tests is deselected anyway, so it is not imported at all. The mark alone decides.
    """
    if collection_path.suffix != '.py' or not collection_path.name.startswith('test_'):
        return None
    deselected = (config.getoption('markexpr', '') or '').strip() == 'not ros'
    if (deselected or not ROS_AVAILABLE) and marked_ros(collection_path):
        return True
    return None


@pytest.hookimpl(wrapper=True, tryfirst=True)
def pytest_runtest_makereport(item, call):
    """Mark a test that failed, so that its fixtures can clear what it left behind."""
    report = yield
    if report.failed:
        item.ddt_failed = True
    return report


def destroy_nodes_of(context):
    """
    Destroy every node still alive in ``context``.

    A failed test keeps its nodes alive through its traceback, and a node outlives the
    shutdown of its context: its subscriptions would stay on the domain and answer the
    subscriber counts of the tests after it. Only after a failure: the scan costs about
    0.06 s here.
    """
    from rclpy.node import Node
    for node in [obj for obj in gc.get_objects() if isinstance(obj, Node)]:
        if node.context is context:
            node.destroy_node()


@pytest.fixture
def ros_context(request):
    """Yield an initialized rclpy context of the test's own; shut it down afterwards."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    if getattr(request.node, 'ddt_failed', False):
        destroy_nodes_of(context)
    rclpy.try_shutdown(context=context)
