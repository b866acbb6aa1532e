# Copyright 2017 Open Source Robotics Foundation, Inc.
# Licensed under the Apache License, Version 2.0 (the standard ament_python lint test).

import configparser
from pathlib import Path

import ament_flake8
from ament_flake8.main import main_with_errors
import pytest

pytestmark = pytest.mark.ros   # the module imports the ROS stack


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8(tmp_path):
    # ament's configuration, checked in this process (jobs = 1): flake8's worker processes
    # are forks of the test session, whose earlier ROS tests leave threads running, and a
    # fork of a process with threads can hang (a worker once did, for the whole timeout)
    config = configparser.ConfigParser()
    config.read(Path(ament_flake8.__file__).parent / 'configuration' / 'ament_flake8.ini')
    config['flake8']['jobs'] = '1'
    path = tmp_path / 'flake8.ini'
    with path.open('w') as stream:
        config.write(stream)
    # not the copy of the package that `make mutants` leaves in mutants/
    mutants = Path(__file__).resolve().parents[1] / 'mutants'
    rc, errors = main_with_errors(argv=['--config', str(path), '--exclude', str(mutants)])
    assert rc == 0, \
        'Found %d code style errors / warnings:\n' % len(errors) + \
        '\n'.join(errors)
