"""
Offline: the speed-scale filter's closed form against its matrix form, on the offline runs.

The filter's steps are written out on floats (``core/estimation.py``: :func:`predicted`,
:func:`corrected`); the matrix form (J P J^T + Q, the Kalman gain and the Joseph form in
numpy, ``test_estimation_units.py``) is the textbook statement of the same steps. This
runs the shipped scenarios and ten robust members with each law whose state comes from
the filter, and at every call of a step also evaluates the matrix form on the same
inputs: it prints the largest difference of the state and of the covariance (relative to
its largest entry) over all calls (what the steps cost is ``ddt bench``'s
``Tracker.step`` figure).

The closed-loop logs themselves agree to rounding only where nothing in the loop is
discontinuous: the simulated encoders count whole ticks and the MPC's solver stops on a
tolerance, so a rounding-level change there can move a tick or an iterate.

    .venv/bin/python test/bench_filter_forms.py
"""

from pathlib import Path

from diff_drive_tracking.boundary.scenario_file import load_scenario
from diff_drive_tracking.core import estimation
from diff_drive_tracking.core.simulation import simulate
from diff_drive_tracking.studies.benchmark import load_suite, suite_scenario
import numpy as np
from test_estimation_units import matrix_correct, matrix_predict

ROBUST_MEMBERS = 10


class Compared:
    """The largest differences seen."""

    def __init__(self, closed_predict, closed_correct):
        self.closed_predict, self.closed_correct = closed_predict, closed_correct
        self.state = self.cov = 0.0
        self.calls = 0

    def predict(self, state, cov, twist, twist_var, dt, drift, slip):
        """Run the closed form, and the matrix form beside it."""
        new, moved = self.closed_predict(state, cov, twist, twist_var, dt, drift, slip)
        want = matrix_predict(np.asarray(state), np.asarray(cov), twist,
                              np.asarray(twist_var), dt, drift, slip)
        self.cov = max(self.cov, float(np.max(np.abs(np.asarray(moved) - want)) /
                                       np.max(np.abs(want))))
        self.calls += 1
        return new, moved

    def correct(self, state, cov, pose, var, gate):
        """Run the closed form, and the matrix form beside it (but for a jump)."""
        new, new_cov, jumped = self.closed_correct(state, cov, pose, var, gate)
        if not jumped:
            want, want_cov = matrix_correct(np.asarray(state), np.asarray(cov), pose,
                                            np.asarray(var))
            self.state = max(self.state, float(np.max(np.abs(np.asarray(new) - want))))
            self.cov = max(self.cov, float(np.max(np.abs(np.asarray(new_cov) - want_cov)) /
                                           np.max(np.abs(want_cov))))
        return new, new_cov, jumped


def main() -> None:
    """Run the filtered runs with both forms side by side; print the differences."""
    compared = Compared(estimation.predicted, estimation.corrected)
    estimation.predicted, estimation.corrected = compared.predict, compared.correct
    scenarios = [load_scenario(str(path)) for path in
                 sorted(Path('config/scenarios').glob('*.yaml')) if 'training' not in path.name]
    scenarios += [suite_scenario(name)
                  for name in list(load_suite('robust').scenarios)[:ROBUST_MEMBERS]]
    runs = 0
    for scenario in scenarios:
        if scenario.controller.estimator.filtered:
            simulate(scenario)
            runs += 1
    print(f'{runs} runs, {compared.calls} predictions: largest difference of the state '
          f'{compared.state:.2g} (m, rad, scale), of the covariance {compared.cov:.2g} of its '
          f'largest entry')


if __name__ == '__main__':
    main()
