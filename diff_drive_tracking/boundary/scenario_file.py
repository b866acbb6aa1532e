"""
Read scenario files (YAML) into :class:`~diff_drive_tracking.core.scenario.Scenario`.

The schema and its validation live in the pure core (:mod:`..core.scenario`); this module
only does the file I/O and turns YAML syntax errors into the same one-line
:class:`~diff_drive_tracking.core.scenario.ScenarioError`.
"""

import csv
import os
from pathlib import Path
from typing import Any, Dict, List, Optional, Union

import yaml

from ..core.scenario import Scenario, scenario_from_dict, ScenarioError

SCENARIO_DIR = Path(__file__).resolve().parents[2] / 'config' / 'scenarios'


def find_scenario(name: Union[str, os.PathLike]) -> Path:
    """
    Resolve a scenario given as a path or as the name of a file in config/scenarios.

    :param name: a path to a YAML file, or a bare name like ``paper_circle``
    :return: the path of the scenario file
    :raises ScenarioError: if no such file exists
    """
    path = Path(name).expanduser()
    try:
        if path.is_file():
            return path
    except OSError as error:     # a name too long for the file system, say
        msg = f'scenario {str(name)[:80]!r}: cannot be a file: {error.strerror}'
        raise ScenarioError(msg) from None
    candidates = [SCENARIO_DIR / f'{name}', SCENARIO_DIR / f'{name}.yaml']
    try:
        from ament_index_python.packages import get_package_share_directory
        share = Path(get_package_share_directory('diff_drive_tracking'))
        candidates += [share / 'config' / 'scenarios' / f'{name}.yaml']
    except (ImportError, LookupError, OSError, ValueError):
        pass
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    msg = (f'scenario {str(name)!r}: no such file (looked in the working directory '
           'and in config/scenarios)')
    raise ScenarioError(msg)


class _UniqueKeyLoader(yaml.SafeLoader):
    """PyYAML's safe loader, but a key given twice in one mapping is an error, not the last."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            if key_node.tag == 'tag:yaml.org,2002:merge':
                continue     # `<<: *anchor`: what it merges may be overridden
            key = self.construct_object(key_node, deep=deep)
            if isinstance(key, (str, int, float, bool)) and key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f'key {key!r} is given twice', key_node.start_mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def _read(path: Path):
    try:
        with path.open(encoding='utf-8') as stream:
            return yaml.load(stream, Loader=_UniqueKeyLoader)  # noqa: S506 (a safe loader)
    except yaml.YAMLError as error:
        mark = getattr(error, 'problem_mark', None)
        where = f' at line {mark.line + 1}' if mark is not None else ''
        problem = getattr(error, 'problem', None) or 'is not valid YAML'
        msg = f'scenario {path.name!r}: YAML syntax error{where}: {problem}'
        raise ScenarioError(msg) from None
    except (OSError, UnicodeDecodeError) as error:
        msg = f'scenario {path.name!r}: cannot be read: {error}'
        raise ScenarioError(msg) from None


def write_from_rest(name: Union[str, os.PathLike], directory: Union[str, os.PathLike]) -> Path:
    """
    Write a copy of a scenario whose robot starts at rest, for real-time runs.

    A real-time simulator holds the robot still until the first command, so a fair offline
    comparison starts from rest too.

    :return: the path of the copy (same file name, in ``directory``)
    """
    return write_variant(name, directory, initial={'speed': 0.0})


def write_variant(name: Union[str, os.PathLike], directory: Union[str, os.PathLike], *,
                  controller: Optional[Dict[str, Any]] = None,
                  initial: Optional[Dict[str, Any]] = None, file_name: str = '') -> Path:
    """
    Write a copy of a scenario with some controller or initial-state keys replaced.

    :param controller: keys of the ``controller`` section to set
    :param initial: keys of the ``initial`` section to set
    :param file_name: the copy's file name (default: the original's)
    :return: the path of the copy, in ``directory``
    :raises ScenarioError: if the scenario, or the copy, is malformed
    """
    path = find_scenario(name)
    load_scenario(path)   # refuse a malformed scenario before copying it
    data = _resolve_path_file(_read(path), path)   # the copy carries the file's points
    for section, values in (('controller', controller), ('initial', initial)):
        if values:
            data.setdefault(section, {}).update(values)
    copy = Path(directory) / (file_name or path.name)
    with copy.open('w', encoding='utf-8') as stream:
        yaml.safe_dump(data, stream, sort_keys=False)
    load_scenario(copy)
    return copy


def read_path_file(path: Union[str, os.PathLike], *, source: str = '') -> List[Dict[str, float]]:
    """
    Read a path CSV: a header naming the columns x, y and optionally t and yaw, then rows.

    Without a t column the poses are untimed (the time law times them).

    :param path: the CSV file
    :param source: the scenario it belongs to, for error messages
    :return: the points as {x, y[, t][, yaw]} mappings
    :raises ScenarioError: naming the file, the line and what is wrong
    """
    path = Path(path)
    where = f'scenario {source!r}: trajectory.file {path.name!r}' if source else \
        f'path file {path.name!r}'
    try:
        with path.open(encoding='utf-8', newline='') as stream:
            rows = list(csv.reader(stream))
    except (OSError, UnicodeDecodeError) as error:
        msg = f'{where}: cannot be read: {error}'
        raise ScenarioError(msg) from None
    rows = [row for row in rows if row and not row[0].lstrip().startswith('#')]
    if not rows:
        msg = f'{where}: is empty (a header x,y[,t][,yaw] and rows are needed)'
        raise ScenarioError(msg)
    header = [name.strip() for name in rows[0]]
    unknown = sorted(set(header) - {'t', 'x', 'y', 'yaw'})
    if unknown or not {'x', 'y'} <= set(header):
        msg = (f'{where}: line 1: the header must name x, y and optionally t and yaw, '
               f'got {",".join(header)}')
        raise ScenarioError(msg)
    points = []
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            msg = f'{where}: line {number}: {len(row)} values for {len(header)} columns'
            raise ScenarioError(msg)
        try:
            values = {name: float(value) for name, value in zip(header, row)}
        except ValueError:
            msg = f'{where}: line {number}: not a number in {",".join(row)}'
            raise ScenarioError(msg) from None
        points.append(values)
    return points


def _resolve_path_file(data, path: Path):
    """Replace a path_file trajectory by the waypoints of its CSV (relative to the file)."""
    trajectory = data.get('trajectory') if isinstance(data, dict) else None
    if not isinstance(trajectory, dict) or trajectory.get('type') != 'path_file':
        return data
    file_name = trajectory.get('file')
    if not isinstance(file_name, str) or not file_name:
        msg = f'scenario {path.name!r}: trajectory.file must name a CSV file, got {file_name!r}'
        raise ScenarioError(msg)
    csv_path = Path(file_name).expanduser()
    if not csv_path.is_absolute():
        csv_path = path.parent / csv_path
    points = read_path_file(csv_path, source=path.name)
    resolved = {key: value for key, value in trajectory.items() if key != 'file'}
    resolved.update(type='waypoints', points=points)
    return {**data, 'trajectory': resolved}


def load_scenario(name: Union[str, os.PathLike]) -> Scenario:
    """
    Load and validate a scenario file.

    :param name: a path, or a scenario name from config/scenarios
    :return: the validated scenario
    :raises ScenarioError: one line naming the file, the key and what is allowed
    """
    path = find_scenario(name)
    data = _resolve_path_file(_read(path), path)
    return scenario_from_dict(data, source=path.name)
