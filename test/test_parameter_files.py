"""The shipped parameter files load into the nodes exactly as written."""

from pathlib import Path

from diff_drive_tracking.nodes.controller import Controller
from diff_drive_tracking.nodes.recorder import Recorder
from diff_drive_tracking.nodes.simulator import Simulator
from diff_drive_tracking.nodes.trajectory_publisher import TrajectoryPublisher
import pytest
import rclpy
import yaml

pytestmark = pytest.mark.ros
CONFIG = Path(__file__).resolve().parent.parent / 'config'


@pytest.mark.parametrize('namespace', ['', '/robot1'])
@pytest.mark.parametrize('name, cls', [('controller', Controller), ('simulator', Simulator),
                                       ('trajectory_publisher', TrajectoryPublisher)])
def test_parameter_file_is_what_the_node_runs_with(name, cls, namespace):
    path = CONFIG / f'{name}.yaml'
    written = yaml.safe_load(path.read_text())[f'/**/{name}']['ros__parameters']
    context = rclpy.Context()
    remap = ['-r', f'__ns:={namespace}'] if namespace else []
    rclpy.init(args=['--ros-args', *remap, '--params-file', str(path)], context=context)
    try:
        node = cls(context=context)
        assert node.get_namespace() == (namespace or '/')
        for key, value in written.items():
            assert node.get_parameter(key).value == value, key
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def test_recorder_parameter_file_is_what_the_recorder_runs_with(tmp_path):
    path = CONFIG / 'recorder.yaml'
    written = yaml.safe_load(path.read_text())['/**/recorder']['ros__parameters']
    context = rclpy.Context()
    output = tmp_path / 'bag'   # instead of a new bag in the working directory
    rclpy.init(args=['--ros-args', '--params-file', str(path), '-p', f'output:={output}'],
               context=context)
    try:
        node = Recorder(context=context)
        for key, value in written.items():
            if key != 'output':
                assert node.get_parameter(key).value == value, key
        assert node.output == output
        node.stop()
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


@pytest.mark.parametrize('name, cls', [('controller', Controller), ('simulator', Simulator),
                                       ('trajectory_publisher', TrajectoryPublisher)])
def test_the_node_declares_its_schema(name, cls):
    from diff_drive_tracking.core.parameters import SCHEMAS
    from diff_drive_tracking.nodes.parameters import ROS_PARAMETERS
    context = rclpy.Context()
    rclpy.init(args=['--ros-args'], context=context)
    try:
        node = cls(context=context)
        specs = {spec.name: spec for spec in SCHEMAS[name]}
        listed = node.list_parameters([], 0).names
        declared = {n for n in listed if n not in ROS_PARAMETERS}
        assert declared == set(specs)
        for spec in specs.values():
            described = node.describe_parameter(spec.name)
            assert (described.description, described.read_only,
                    described.additional_constraints) == \
                (spec.description, spec.read_only, spec.constraints), spec.name
            if spec.default != ():
                value = node.get_parameter(spec.name).value
                assert (tuple(value) if isinstance(value, list) else value) == spec.default
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
