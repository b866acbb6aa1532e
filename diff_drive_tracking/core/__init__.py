"""
The pure core of diff_drive_tracking: numpy and the standard library only, no ROS.

- :mod:`.trajectory`: references with exact derivatives (circle, figure-eight, line)
- :mod:`.control`: the feedforward-feedback law of the paper, eqs. (9)-(16)
- :mod:`.model`: unicycle (eq. 1) and differential-drive wheel relations (eqs. 2-5)
- :mod:`.disturbance`: timed disturbances, model uncertainty, odometry noise
- :mod:`.plant`: the real robot = model + disturbances
- :mod:`.metrics`: RMSE per axis (eq. 17) and further tracking metrics
- :mod:`.scenario`: one experiment, validated from a mapping
- :mod:`.simulation`: the offline closed loop
"""
