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


def expected(name):
    """Return what the node is to run with from the file: the schema's, SHIPPED's values."""
    from diff_drive_tracking.boundary.parameter_files import SHIPPED
    from diff_drive_tracking.core.parameters import SCHEMAS
    values = {spec.name: list(spec.default) if isinstance(spec.default, tuple)
              else spec.default for spec in SCHEMAS[name]}
    values.update({key: value for key, (value, _) in SHIPPED.get(name, {}).items()})
    return {key: value for key, value in values.items() if value != []}


@pytest.mark.parametrize('namespace', ['', '/robot1'])
@pytest.mark.parametrize('name, cls', [('controller', Controller), ('simulator', Simulator),
                                       ('trajectory_publisher', TrajectoryPublisher),
                                       ('recorder', Recorder)])
def test_parameter_file_is_what_the_node_runs_with(name, cls, namespace, tmp_path):
    # the file says every parameter, at the schema's default or the value SHIPPED gives
    # (a TurtleBot3 Burger); the node, given the file, runs with those values, which for
    # the shipped ones are not the defaults, so a file the node did not read would fail
    path = CONFIG / f'{name}.yaml'
    written = yaml.safe_load(path.read_text())[f'/**/{name}']['ros__parameters']
    assert written == expected(name)
    context = rclpy.Context()
    remap = ['-r', f'__ns:={namespace}'] if namespace else []
    output = ['-p', f'output:={tmp_path / "bag"}'] if name == 'recorder' else []
    rclpy.init(args=['--ros-args', *remap, '--params-file', str(path), *output],
               context=context)
    try:
        node = cls(context=context)
        assert node.get_namespace() == (namespace or '/')
        for key, value in expected(name).items():
            if key != 'output':
                assert node.get_parameter(key).value == value, key
        if name == 'recorder':
            assert node.output == tmp_path / 'bag'
            node.stop()
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


@pytest.mark.parametrize('name, cls', [('controller', Controller), ('simulator', Simulator),
                                       ('trajectory_publisher', TrajectoryPublisher),
                                       ('recorder', Recorder)])
def test_the_node_declares_its_schema(name, cls, tmp_path):
    from diff_drive_tracking.core.parameters import SCHEMAS
    from diff_drive_tracking.nodes.parameters import ROS_PARAMETERS
    context = rclpy.Context()
    output = ['-p', f'output:={tmp_path / "bag"}'] if name == 'recorder' else []
    rclpy.init(args=['--ros-args', *output], context=context)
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
            if spec.default != () and not output:
                value = node.get_parameter(spec.name).value
                assert (tuple(value) if isinstance(value, list) else value) == spec.default
        if output:
            node.stop()
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
