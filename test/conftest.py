"""Test session set-up: a private ROS log directory and a ROS domain of its own."""

import os
import tempfile

# rclpy needs a writable log directory; keep ROS logs out of the user's home.
os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='ddt_ros_log_'))
# Two test sessions on one domain hear each other: give each its own (0..101 on Linux).
os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 100))
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')


import pytest  # noqa: E402


@pytest.fixture
def ros_context():
    """Yield an initialized rclpy context of the test's own; shut it down afterwards."""
    import rclpy
    context = rclpy.Context()
    rclpy.init(context=context)
    yield context
    rclpy.try_shutdown(context=context)
