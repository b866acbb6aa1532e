"""The FF-only calibration of the paper scenarios' disturbances."""

from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.core.laws import Law
from diff_drive_tracking.studies.calibration import calibrate, schedule_for
from diff_drive_tracking.studies.table import PAPER_TABLE_1
import pytest

# rank 1 of `ddt calibrate NAME`, as written into the scenario files (README)
SHIPPED = {
    'paper_circle': (0.06, 0.04, 1.0, 1.04, -0.02),
    'paper_infinity': (0.0, 0.06, 0.97, 1.0, -0.04),
}


@pytest.mark.parametrize('name', sorted(SHIPPED))
def test_shipped_disturbances_are_the_calibrated_schedule(name):
    assert load_scenario(name).disturbances == schedule_for(SHIPPED[name])


@pytest.mark.parametrize('name', sorted(SHIPPED))
def test_calibration_prefers_the_shipped_magnitudes_over_their_neighbours(name):
    linear, angular, radius, track, second = SHIPPED[name]
    grid = {'first_push_linear': (linear,), 'first_push_angular': (angular, angular + 0.03),
            'wheel_radius_scale': (radius,), 'track_width_scale': (track,),
            'second_push_angular': (second,)}
    candidates = calibrate(load_scenario(name), PAPER_TABLE_1[(name, Law.FF)], grid=grid)
    assert [c.deviation for c in candidates] == sorted(c.deviation for c in candidates)
    assert candidates[0].magnitudes == SHIPPED[name]
    assert candidates[0].deviation < 0.05 < candidates[1].deviation


@pytest.mark.parametrize('name', sorted(SHIPPED))
def test_the_whole_grid_ranks_the_shipped_magnitudes_first(name):
    # the whole search of `ddt calibrate`, on the batch runner (seconds, not minutes)
    candidates = calibrate(load_scenario(name), PAPER_TABLE_1[(name, Law.FF)])
    assert len(candidates) == 4 * 4 * 4 * 3 * 3
    assert candidates[0].magnitudes == SHIPPED[name]
