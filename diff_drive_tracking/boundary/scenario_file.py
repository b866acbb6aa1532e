"""
Read scenario files (YAML) into :class:`~diff_drive_tracking.core.scenario.Scenario`.

The schema and its validation live in the pure core (:mod:`..core.scenario`); this module
only does the file I/O and turns YAML syntax errors into the same one-line
:class:`~diff_drive_tracking.core.scenario.ScenarioError`.
"""

import os
from pathlib import Path
from typing import Any, Dict, Optional, Union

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
    if path.is_file():
        return path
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


def _read(path: Path):
    try:
        with path.open(encoding='utf-8') as stream:
            return yaml.safe_load(stream)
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
    data = _read(path)
    load_scenario(path)   # refuse a malformed scenario before copying it
    for section, values in (('controller', controller), ('initial', initial)):
        if values:
            data.setdefault(section, {}).update(values)
    copy = Path(directory) / (file_name or path.name)
    with copy.open('w', encoding='utf-8') as stream:
        yaml.safe_dump(data, stream, sort_keys=False)
    load_scenario(copy)
    return copy


def load_scenario(name: Union[str, os.PathLike]) -> Scenario:
    """
    Load and validate a scenario file.

    :param name: a path, or a scenario name from config/scenarios
    :return: the validated scenario
    :raises ScenarioError: one line naming the file, the key and what is allowed
    """
    path = find_scenario(name)
    data = _read(path)
    return scenario_from_dict(data, source=path.name)
