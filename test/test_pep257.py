# Copyright 2015 Open Source Robotics Foundation, Inc.
# Licensed under the Apache License, Version 2.0 (the standard ament_python lint test).

from ament_pep257.main import main
import pytest

pytestmark = pytest.mark.ros   # the module imports the ROS stack


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257():
    # not the copy of the package that `make mutants` leaves in mutants/
    rc = main(argv=['.', 'test', '--exclude', 'mutants'])
    assert rc == 0, 'Found code style errors / warnings'
