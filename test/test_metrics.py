"""Eq. (17) and the further tracking metrics on hand-computed cases."""

import math

from diff_drive_tracking.core.metrics import rmse, tracking_metrics
import numpy as np
import pytest


def test_rmse_of_eq_17_on_a_hand_computed_case():
    # errors 0, 1, -2: sqrt((0 + 1 + 4) / 3)
    assert rmse(np.array([1.0, 2.0, -1.0]), np.array([1.0, 1.0, 1.0])) == \
        pytest.approx(math.sqrt(5.0 / 3.0), rel=1e-15)


def test_rmse_refuses_mismatched_or_empty_series():
    with pytest.raises(ValueError, match='equally long'):
        rmse(np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match='non-empty'):
        rmse(np.zeros(0), np.zeros(0))


def test_along_and_cross_track_split_the_error_in_the_reference_frame():
    # reference heading +90 deg (moving along +y); the robot is 0.1 ahead and 0.2 to the right
    t = np.array([0.0, 1.0])
    m = tracking_metrics(t, x=np.array([0.2, 0.2]), y=np.array([0.1, 1.1]),
                         theta=np.full(2, math.pi / 2), x_ref=np.zeros(2),
                         y_ref=np.array([0.0, 1.0]), theta_ref=np.full(2, math.pi / 2))
    assert m.rmse_along_track == pytest.approx(0.1)
    assert m.rmse_cross_track == pytest.approx(0.2)
    assert m.rmse_x == pytest.approx(0.2) and m.rmse_y == pytest.approx(0.1)
    assert m.rmse_position == pytest.approx(math.hypot(0.1, 0.2))
    assert m.max_position_error == pytest.approx(math.hypot(0.1, 0.2))


def test_heading_error_is_wrapped():
    m = tracking_metrics(np.zeros(1), np.zeros(1), np.zeros(1), np.array([math.pi - 0.05]),
                         np.zeros(1), np.zeros(1), np.array([-math.pi + 0.05]))
    assert m.rmse_heading == pytest.approx(0.1)


def test_window_restricts_the_samples():
    t = np.arange(10.0)
    x = np.where(t < 5.0, 1.0, 0.0)
    zeros = np.zeros(10)
    whole = tracking_metrics(t, x, zeros, zeros, zeros, zeros, zeros)
    late = tracking_metrics(t, x, zeros, zeros, zeros, zeros, zeros, window_start=5.0)
    early = tracking_metrics(t, x, zeros, zeros, zeros, zeros, zeros, window_end=4.0)
    assert whole.rmse_x == pytest.approx(math.sqrt(0.5))
    assert late.rmse_x == 0.0 and late.samples == 5 and late.t_start == 5.0
    assert early.rmse_x == 1.0 and early.t_end == 4.0
    with pytest.raises(ValueError, match='no samples in the window'):
        tracking_metrics(t, x, zeros, zeros, zeros, zeros, zeros, window_start=20.0)
