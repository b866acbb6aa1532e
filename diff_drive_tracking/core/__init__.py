"""
The pure core of diff_drive_tracking: numpy and the standard library only, no ROS.

- :mod:`.trajectories`: references with exact derivatives (analytic: circle, figure-eight,
  line)
- :mod:`.laws`: the tracking laws behind one interface; the paper's feedforward-feedback
  law, eqs. (9)-(16), in :mod:`.laws.feedforward_feedback`
- :mod:`.model`: unicycle (eq. 1) and differential-drive wheel relations (eqs. 2-5)
- :mod:`.disturbance`: timed disturbances, model uncertainty, odometry noise
- :mod:`.plant`: the real robot = model + disturbances
- :mod:`.metrics`: RMSE per axis (eq. 17) and further tracking metrics
- :mod:`.scenario`: one experiment, validated from a mapping
- :mod:`.supervision`: whether the controller may track, the reference at a stamp, the
  ramp to rest
- :mod:`.tracker`: one control cycle (supervision plus the law), shared by the node and the
  offline runner
- :mod:`.simulation`: the offline closed loop
- :mod:`.batch`: the same closed loop for many runs at once, as arrays over the runs
"""
