"""package.xml declares what the code imports, each by a rosdep key that resolves."""

import ast
from pathlib import Path
import re
import sys
import xml.etree.ElementTree as ElementTree

import yaml

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / 'diff_drive_tracking'

# the rosdep key of each module the code imports that is not the standard library's
KEYS = {
    'ament_index_python': 'ament_index_python', 'rclpy': 'rclpy',
    'rcl_interfaces': 'rcl_interfaces', 'geometry_msgs': 'geometry_msgs',
    'nav_msgs': 'nav_msgs', 'std_msgs': 'std_msgs', 'diagnostic_msgs': 'diagnostic_msgs',
    'visualization_msgs': 'visualization_msgs', 'lifecycle_msgs': 'lifecycle_msgs',
    'std_srvs': 'std_srvs', 'rosgraph_msgs': 'rosgraph_msgs', 'sensor_msgs': 'sensor_msgs',
    'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
    'matplotlib': 'python3-matplotlib', 'rosbags': 'python3-rosbags-pip',
    'mujoco': 'python3-mujoco-pip', 'mcap': 'python3-mcap-pip',
    'osqp': 'python3-osqp-pip', 'optuna': 'python3-optuna-pip',
    # the tests'
    'pytest': 'python3-pytest', 'hypothesis': 'python3-hypothesis',
    'mcap_ros2': 'mcap-ros2-support', 'ament_flake8': 'ament_flake8',
    'ament_pep257': 'ament_pep257',
}
# a ROS package is its own key; the others must be in ros/rosdistro's rosdep/python.yaml
# (these were read there) or in the package's own config/rosdep.yaml
ROSDISTRO_KEYS = {'python3-numpy', 'python3-scipy', 'python3-yaml', 'python3-matplotlib',
                  'python3-rosbags-pip', 'python3-mujoco-pip', 'python3-pytest',
                  'python3-pytest-timeout', 'python3-hypothesis', 'mcap-ros2-support'}
OPTIONAL = {'distributed'}   # setup.py's extra "dask", imported only when asked for
TEST_HELPERS = {path.stem for path in (ROOT / 'test').glob('*.py')}


def imported(paths) -> set:
    """Return the top-level modules that the files import, but the standard library's."""
    names = set()
    for path in paths:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names.update(alias.name.split('.')[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names.add(node.module.split('.')[0])
    return names - set(sys.stdlib_module_names) - {'diff_drive_tracking'}


def declared(*tags) -> set:
    """Return the keys of package.xml's dependency tags ``tags``."""
    root = ElementTree.parse(ROOT / 'package.xml').getroot()
    return {element.text.strip() for tag in tags for element in root.iter(tag)}


def test_every_import_of_the_code_is_an_exec_dependency():
    imports = imported(PACKAGE.rglob('*.py')) - OPTIONAL
    assert imports - KEYS.keys() == set(), 'an import without a rosdep key in KEYS'
    assert {KEYS[name] for name in imports} <= declared('exec_depend', 'depend')


def test_every_import_of_the_tests_is_a_dependency():
    imports = imported((ROOT / 'test').glob('*.py')) - TEST_HELPERS - OPTIONAL
    assert imports - KEYS.keys() == set(), 'an import without a rosdep key in KEYS'
    assert {KEYS[name] for name in imports} <= declared('exec_depend', 'depend', 'test_depend')


def test_every_key_resolves_upstream_or_in_the_shipped_rosdep_file():
    own = yaml.safe_load((ROOT / 'config' / 'rosdep.yaml').read_text())
    pinned = {line.split('==')[0].lower() for line in
              (ROOT / 'requirements.txt').read_text().splitlines() if '==' in line}
    python_keys = {key for key in declared('exec_depend', 'depend', 'test_depend')
                   if key.startswith('python3-') or key.endswith('-support')}
    assert python_keys - ROSDISTRO_KEYS - own.keys() == set()
    assert own.keys() & ROSDISTRO_KEYS == set(), 'a key of our own that rosdistro has'
    for key, rule in own.items():
        assert re.fullmatch(r'python3-[a-z0-9-]+-pip', key), key
        for package in rule['*']['pip']['packages']:
            assert package.lower() in pinned, f'{package} is not pinned in requirements.txt'


def test_the_check_sees_an_import_the_manifest_lacks(tmp_path):
    module = tmp_path / 'law.py'
    module.write_text('import json\nimport osqp.interface\nfrom . import sibling\n')
    assert imported([module]) == {'osqp'}
