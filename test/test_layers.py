"""
The package's floors hold: each imports only its own floor and the floors below it.

The floors, bottom up (see docs/layout.md): ``core`` (numpy, scipy, osqp, mujoco and the standard
library), ``boundary`` (messages and scenario files <-> core values), ``bags`` (rosbag2
files, analysis, figures), ``nodes`` (the ROS 2 nodes and their plumbing), ``studies``
(what the ``ddt`` commands run), and ``cli``. The imports are read from the source (every
``import`` statement, also those inside functions), so nothing has to be importable here.
"""

import ast
from pathlib import Path
import sys
from typing import Dict, List, Set, Tuple
from xml.etree import ElementTree

import pytest

PACKAGE = 'diff_drive_tracking'
ROOT = Path(__file__).resolve().parent.parent / PACKAGE

FLOORS = ('core', 'boundary', 'bags', 'nodes', 'studies', 'cli')

# Outside packages each floor may import besides the standard library and the floors'
# own; a floor may use what the floors below it may.
OUTSIDE = {
    # scipy: the C2 splines of core/trajectories/sampled; osqp: the QP of core/laws/mpc;
    # mujoco: the physics engine of core/physics (imported only when a base asks for it)
    'core': {'numpy', 'scipy', 'osqp', 'mujoco'},
    'boundary': {'yaml', 'ament_index_python'},
    'bags': {'rosbags', 'mcap', 'matplotlib'},
    'nodes': {'rclpy', 'rcl_interfaces', 'builtin_interfaces', 'geometry_msgs', 'nav_msgs',
              'sensor_msgs', 'std_msgs', 'std_srvs', 'rosgraph_msgs', 'diagnostic_msgs',
              'visualization_msgs', 'lifecycle_msgs'},
    'studies': set(),
    'cli': set(),
}


def module_name(path: Path) -> str:
    """Return the dotted module name of a source file of the package."""
    parts = list(path.relative_to(ROOT.parent).with_suffix('').parts)
    if parts[-1] == '__init__':
        parts.pop()
    return '.'.join(parts)


MODULES = {module_name(p): p for p in sorted(ROOT.rglob('*.py'))}


def is_package(name: str) -> bool:
    """Return whether a module name is a package (has an __init__.py)."""
    return MODULES[name].name == '__init__.py'


def imports(name: str) -> List[Tuple[str, int]]:
    """Return (imported module, line) of every import in the module, relative ones resolved."""
    tree = ast.parse(MODULES[name].read_text(), filename=str(MODULES[name]))
    package = name if is_package(name) else name.rpartition('.')[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split('.')
                base = base[:len(base) - node.level + 1]
                target = '.'.join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            # 'from pkg import mod' imports the submodule when there is one
            for alias in node.names:
                sub = f'{target}.{alias.name}'
                found.append((sub if sub in MODULES else target, node.lineno))
    return found


def floor_of(name: str) -> str:
    """Return the floor of a module of the package ('' for the package's own __init__)."""
    parts = name.split('.')
    return '' if len(parts) == 1 else parts[1]


def allowed_outside(floor: str) -> Set[str]:
    """Return the outside packages a floor may import (its own and the floors' below)."""
    allowed = set()
    for below in FLOORS[:FLOORS.index(floor) + 1]:
        allowed |= OUTSIDE[below]
    return allowed


def test_every_module_sits_on_a_floor():
    stray = [name for name in MODULES if floor_of(name) not in FLOORS + ('',)]
    assert not stray, f'modules outside every floor: {stray}; move them into one (README)'


def test_the_import_reader_sees_the_known_edges():
    # the checks below are only as good as this reader: it must find these real imports
    assert f'{PACKAGE}.core.laws' in {t for t, _ in imports(f'{PACKAGE}.core.tracker')}
    edges = {target for target, _ in imports(f'{PACKAGE}.nodes.controller')}
    assert {f'{PACKAGE}.boundary.conversions', f'{PACKAGE}.nodes.parameters',
            f'{PACKAGE}.core.tracker', 'rclpy.node'} <= edges
    lazy = {target for target, _ in imports(f'{PACKAGE}.cli')}
    assert f'{PACKAGE}.studies.experiment' in lazy      # imported inside a function


@pytest.mark.parametrize('name', sorted(n for n in MODULES if floor_of(n)))
def test_imports_go_only_to_the_same_floor_or_below(name):
    floor = FLOORS.index(floor_of(name))
    upward = [f'line {line}: {target}' for target, line in imports(name)
              if target.startswith(PACKAGE + '.') and floor_of(target) in FLOORS and
              FLOORS.index(floor_of(target)) > floor]
    assert not upward, f'{name} ({FLOORS[floor]}) imports from a floor above: {upward}'


@pytest.mark.parametrize('name', sorted(n for n in MODULES if floor_of(n)))
def test_outside_packages_are_those_the_floor_allows(name):
    allowed = allowed_outside(floor_of(name)) | set(sys.stdlib_module_names) | {PACKAGE}
    if floor_of(name) in ('studies', 'cli'):
        return  # the top floors may use anything installed
    foreign = [f'line {line}: {target}' for target, line in imports(name)
               if target.split('.')[0] not in allowed]
    assert not foreign, f'{name} ({floor_of(name)}) imports {foreign}'


def test_the_core_imports_neither_ros_nor_files_nor_anything_above_it():
    for name in (n for n in MODULES if floor_of(n) == 'core'):
        for target, line in imports(name):
            top = target.split('.')[0]
            allowed = {'numpy', 'scipy', 'osqp', 'mujoco', PACKAGE} | set(sys.stdlib_module_names)
            assert top in allowed, (name, line)
            if top == PACKAGE:
                assert floor_of(target) == 'core', (name, line, target)


def test_the_module_import_graph_has_no_cycle():
    graph: Dict[str, Set[str]] = {
        name: {t for t, _ in imports(name) if t in MODULES and t != name} for name in MODULES}
    state: Dict[str, int] = {}   # 1: on the current path, 2: done

    def visit(name: str, path: List[str]) -> None:
        state[name] = 1
        for target in sorted(graph[name]):
            if state.get(target) == 1:
                cycle = path[path.index(target):] + [name, target]
                pytest.fail('import cycle: ' + ' -> '.join(cycle))
            if target not in state:
                visit(target, path + [name])
        state[name] = 2

    for name in sorted(MODULES):
        if name not in state:
            visit(name, [])


# package.xml key of an import that is not named as it is imported; pip: requirements.txt
# (distributed: the optional [dask] extra, imported only for --workers and --scheduler)
DEPENDENCY_KEYS = {'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'yaml': 'python3-yaml',
                   'matplotlib': 'python3-matplotlib', 'rosbags': 'pip', 'mcap': 'pip',
                   'optuna': 'pip', 'distributed': 'pip', 'osqp': 'pip',
                   'mujoco': 'pip'}


def test_every_outside_import_is_declared_in_package_xml():
    """Check that package.xml names every import: rosdep installs only what it names."""
    root = ElementTree.parse(ROOT.parent / 'package.xml').getroot()
    declared = {e.text.strip() for e in root if e.tag in ('depend', 'exec_depend')}
    requirements = (ROOT.parent / 'requirements.txt').read_text()
    missing = []
    for name in MODULES:
        for target, line in imports(name):
            top = target.split('.')[0]
            if top in sys.stdlib_module_names or top == PACKAGE:
                continue
            key = DEPENDENCY_KEYS.get(top, top)
            if key == 'pip':
                if top not in requirements:
                    missing.append(f'{name} line {line}: {top} (not in requirements.txt)')
            elif key not in declared:
                missing.append(f'{name} line {line}: {top} (no exec_depend {key})')
    assert not missing, missing
