"""Shortened copies of the shipped scenarios, for the tests that need only seconds."""

from diff_drive_tracking.boundary.scenario_file import find_scenario
import yaml


def short_scenario(directory, name, duration, **sections):
    """
    Write a copy of the shipped scenario ``name`` that lasts ``duration`` s; return its path.

    For the tests of a property that a few seconds show as well as the full run (lockstep
    against offline, a process boundary, a fleet): the same file with only its duration cut,
    and each of ``sections`` (``actuators={'dead_time': 0.04}``) set as given.
    """
    document = yaml.safe_load(find_scenario(name).read_text())
    document['duration'] = float(duration)
    document.update(sections)
    path = directory / f'{name}.yaml'
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return path
