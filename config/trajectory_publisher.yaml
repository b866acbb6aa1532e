# trajectory_publisher: a 1 m circle at 0.16 m/s, within a TurtleBot3's limits.
#   ros2 run diff_drive_tracking trajectory_publisher --ros-args \
#     --params-file config/trajectory_publisher.yaml
/**/trajectory_publisher:   # any namespace (-r __ns:=/robot1): a bare name would apply only at the root
  ros__parameters:
    scenario: ''                  # a scenario file or name overrides trajectory.* and duration
    trajectory.type: circle       # circle | figure_eight | line
    trajectory.radius: 1.0        # [m]
    trajectory.period: 40.0       # [s] per lap
    trajectory.center_x: 0.0      # [m]
    trajectory.center_y: 0.0      # [m]
    trajectory.phase: 0.0         # [rad]
    trajectory.direction: ccw
    duration: 80.0                # [s] two laps
    publish_rate: 50.0            # [Hz]
    path_period: 0.1              # [s]
    start_time: -1.0              # negative: first clock reading + start_delay
    start_delay: 2.0              # [s] time for the controller to connect
    frame_id: odom
    child_frame_id: base_link
    anchor: robot                 # robot: start where the first odometry is | fixed
