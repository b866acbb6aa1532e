"""
The parameter files and the parameter tables, generated from the nodes' schemas.

``config/<node>.yaml`` holds every parameter of the node, each under a comment with its
description, unit and range, at the schema's default unless :data:`SHIPPED` gives the
value the shipped file runs with (a TurtleBot3 Burger, the robot whose geometry the
defaults already describe) and why. The tables of the README and of
``docs/parameters.md`` are markdown, between ``<!-- parameters:<node> -->`` and
``<!-- /parameters -->``; ``docs/scenarios.md`` holds the scenario file's reference
(:mod:`.scenario_reference`). :func:`stale` says which of them differ from what the schemas
give, and :func:`write` makes them agree (``ddt parameters --write``).
"""

from pathlib import Path
import textwrap
from typing import Any, Dict, List, Tuple

import yaml

from .scenario_reference import with_reference
from ..core.parameters import SCHEMAS, Spec

WIDTH = 99
INDENT = ' ' * 4
# the shipped files' values where they are not the defaults: {node: {name: (value, why)}}
SHIPPED: Dict[str, Dict[str, Tuple[Any, str]]] = {
    'controller': {
        'max_linear_speed': (0.22, 'TurtleBot3 Burger limit'),
        'max_angular_speed': (2.84, 'TurtleBot3 Burger limit'),
        'max_linear_acceleration': (1.0, 'gentle on a small base'),
        'max_wheel_speed': (6.67, '0.22 m/s at the rim of a TurtleBot3 Burger wheel'),
    },
    'simulator': {
        'initial_x': (1.0, 'the start of the default circle'),
        'initial_theta': (1.5707963267948966, 'along the default circle'),
        'max_wheel_speed': (6.67, 'a TurtleBot3 Burger wheel, 0.22 m/s at the rim'),
        'position_noise_std': (0.001, 'odometry noise like a real base'),
        'heading_noise_std': (0.002, 'odometry noise like a real base'),
        'seed': (1, 'a fixed noise sequence'),
    },
    'trajectory_publisher': {
        'trajectory.period': (40.0, 'a 1 m circle at 0.16 m/s, within a TurtleBot3 limits'),
        'duration': (80.0, 'two laps'),
        'start_delay': (2.0, 'the loop is up before the reference moves'),
    },
}
HEADERS = {
    'controller': 'controller: tracking a timed reference with a real or simulated '
                  'diff-drive base.',
    'simulator': 'simulator: a kinematic stand-in for a TurtleBot3-sized base.',
    'trajectory_publisher': 'trajectory_publisher: the reference as a Path and as odometry '
                            'over time.',
    'recorder': 'recorder: every topic of a run, to a rosbag2 MCAP bag under bags/ (give '
                '-p output:=bags/my_run). For a lockstep run also set use_sim_time: true and '
                'subscribe_last: [odom], and give the simulator lockstep_wait_for: '
                '[recorder] (it then starts once the recorder hears everything).',
}
TABLE_START = '<!-- parameters:{node} -->'
TABLE_END = '<!-- /parameters -->'


def _scalar(value: Any) -> str:
    """Return ``value`` as a YAML flow scalar or sequence (floats stay floats)."""
    if isinstance(value, tuple):
        value = list(value)
    text = yaml.safe_dump(value, default_flow_style=True, width=1000).strip()
    return text[:-4].strip() if text.endswith('\n...') else text


def _said(spec: Spec) -> str:
    """Return what a comment or a cell says of ``spec`` besides its description."""
    parts = [f'[{spec.unit}]'] if spec.unit and f'[{spec.unit}' not in spec.description else []
    if spec.constraints:
        parts.append(spec.constraints)
    if spec.read_only:
        parts.append('read-only')
    return '; '.join(parts)


def parameter_file(node: str) -> str:
    """Return the text of ``config/<node>.yaml``."""
    shipped = SHIPPED.get(node, {})
    lines = [*textwrap.wrap(HEADERS[node], WIDTH, initial_indent='# ',
                            subsequent_indent='# '),
             f'#   ros2 run diff_drive_tracking {node} --ros-args --params-file '
             f'config/{node}.yaml',
             '# Generated from the schema (diff_drive_tracking/core/parameters) by '
             '`ddt parameters --write`:',
             '# edit the schema, not this file; a test holds the two equal.',
             f'/**/{node}:   # any namespace (-r __ns:=/robot1); a bare name applies only '
             'at the root',
             '  ros__parameters:']
    for spec in SCHEMAS[node]:
        about = spec.description
        if _said(spec):
            about += f' ({_said(spec)})'
        lines += textwrap.wrap(about, WIDTH, initial_indent=INDENT + '# ',
                               subsequent_indent=INDENT + '#   ')
        value, why = spec.default, ''
        if spec.name in shipped:
            value, why = shipped[spec.name]
            why = f'   # {why} (default {_scalar(spec.default)})'
        if value == ():
            # rcl cannot type an empty list in a file: the node declares it empty
            lines.append(f'{INDENT}# {spec.name}: []   # give a list of strings, or leave it out')
        else:
            lines.append(f'{INDENT}{spec.name}: {_scalar(value)}{why}')
    return '\n'.join(lines) + '\n'


def _cell(text: str) -> str:
    return text.replace('|', '\\|')


def parameter_table(node: str) -> str:
    """Return the markdown table of the node's parameters (name, type, default, about)."""
    rows = ['| parameter | type | default | unit, range | description |',
            '|---|---|---|---|---|']
    for spec in SCHEMAS[node]:
        rows.append(f'| `{spec.name}` | {spec.kind} | `{_scalar(spec.default)}` | '
                    f'{_cell(_said(spec))} | {_cell(spec.description)} |')
    return '\n'.join(rows)


def _with_table(text: str, node: str) -> str:
    """Return ``text`` with the node's table between its markers replaced (if it has them)."""
    start = TABLE_START.format(node=node)
    if start not in text:
        return text
    head, rest = text.split(start, 1)
    _, tail = rest.split(TABLE_END, 1)
    return f'{head}{start}\n{parameter_table(node)}\n{TABLE_END}{tail}'


def generated(root: Path) -> Dict[Path, str]:
    """Return every generated file under ``root`` (the package's source tree) and its text."""
    files = {root / 'config' / f'{node}.yaml': parameter_file(node) for node in SCHEMAS}
    for document in (root / 'README.md', root / 'docs' / 'parameters.md',
                     root / 'docs' / 'scenarios.md'):
        if document.exists():
            text = document.read_text()
            for node in SCHEMAS:
                text = _with_table(text, node)
            files[document] = with_reference(text)
    return files


def _differing(root: Path) -> Dict[Path, str]:
    """Return the generated files under ``root`` that differ, with the text they should have."""
    return {path: text for path, text in generated(root).items()
            if not path.exists() or path.read_text() != text}


def stale(root: Path) -> List[Path]:
    """Return the generated files under ``root`` that differ from what the schemas give."""
    return list(_differing(root))


def write(root: Path) -> List[Path]:
    """Write the generated files that differ; return them."""
    changed = _differing(root)
    for path, text in changed.items():
        path.write_text(text)
    return list(changed)
