# trajectory_publisher: the reference as a Path and as odometry over time.
#   ros2 run diff_drive_tracking trajectory_publisher --ros-args --params-file config/trajectory_publisher.yaml
# Generated from the schema (diff_drive_tracking/core/parameters) by `ddt parameters --write`:
# edit the schema, not this file; a test holds the two equal.
/**/trajectory_publisher:   # any namespace (-r __ns:=/robot1); a bare name applies only at the root
  ros__parameters:
    # Scenario file or name in config/scenarios; when set, the trajectory and duration come from it
    #   and trajectory.* is ignored. (read-only)
    scenario: ''
    # Trajectory type (waypoints and path files: give a scenario). (one of circle, figure_eight,
    #   line, identification; read-only)
    trajectory.type: circle
    # radius of the trajectory (m); used by the types that have it (docs/scenarios.md). ([m]; read-
    #   only)
    trajectory.radius: 1.0
    # period of the trajectory (s); used by the types that have it (docs/scenarios.md). ([s]; read-
    #   only)
    trajectory.period: 40.0   # a 1 m circle at 0.16 m/s, within a TurtleBot3 limits (default 20.0)
    # center_x of the trajectory (m); used by the types that have it (docs/scenarios.md). ([m];
    #   read-only)
    trajectory.center_x: 0.0
    # center_y of the trajectory (m); used by the types that have it (docs/scenarios.md). ([m];
    #   read-only)
    trajectory.center_y: 0.0
    # phase of the trajectory (rad); used by the types that have it (docs/scenarios.md). ([rad];
    #   read-only)
    trajectory.phase: 0.0
    # direction of the trajectory (ccw or cw); used by the types that have it (docs/scenarios.md).
    #   (read-only)
    trajectory.direction: ccw
    # amplitude_x of the trajectory (m); used by the types that have it (docs/scenarios.md). ([m];
    #   read-only)
    trajectory.amplitude_x: 1.0
    # amplitude_y of the trajectory (m); used by the types that have it (docs/scenarios.md). ([m];
    #   read-only)
    trajectory.amplitude_y: 0.5
    # speed of the trajectory (m/s); used by the types that have it (docs/scenarios.md). ([m/s];
    #   read-only)
    trajectory.speed: 0.2
    # heading of the trajectory (rad); used by the types that have it (docs/scenarios.md). ([rad];
    #   read-only)
    trajectory.heading: 0.0
    # start_x of the trajectory (m); used by the types that have it (docs/scenarios.md). ([m];
    #   read-only)
    trajectory.start_x: 0.0
    # start_y of the trajectory (m); used by the types that have it (docs/scenarios.md). ([m];
    #   read-only)
    trajectory.start_y: 0.0
    # profile of the trajectory (constant, trapezoid, stop or reverse); used by the types that have
    #   it (docs/scenarios.md). (read-only)
    trajectory.profile: constant
    # length of the trajectory (m); used by the types that have it (docs/scenarios.md). ([m]; read-
    #   only)
    trajectory.length: 2.0
    # max_acceleration of the trajectory (m/s^2); used by the types that have it
    #   (docs/scenarios.md). ([m/s^2]; read-only)
    trajectory.max_acceleration: 0.5
    # dwell of the trajectory (s); used by the types that have it (docs/scenarios.md). ([s]; read-
    #   only)
    trajectory.dwell: 2.0
    # square of the trajectory (m); used by the types that have it (docs/scenarios.md). ([m]; read-
    #   only)
    trajectory.square: 2.0
    # max_speed of the trajectory (m/s); used by the types that have it (docs/scenarios.md).
    #   ([m/s]; read-only)
    trajectory.max_speed: 0.22
    # max_yaw_rate of the trajectory (rad/s); used by the types that have it (docs/scenarios.md).
    #   ([rad/s]; read-only)
    trajectory.max_yaw_rate: 2.0
    # max_angular_acceleration of the trajectory (rad/s^2); used by the types that have it
    #   (docs/scenarios.md). ([rad/s^2]; read-only)
    trajectory.max_angular_acceleration: 3.0
    # track_width of the trajectory (m); used by the types that have it (docs/scenarios.md). ([m];
    #   read-only)
    trajectory.track_width: 0.16
    # How long the reference runs [s] (ignored with a scenario). (range (0, 1e+06]; read-only)
    duration: 80.0   # two laps (default 60.0)
    # Reference samples per second [Hz]; at least the controller rate, or the controller waits or
    #   extrapolates. (range [0.1, 1000]; read-only)
    publish_rate: 50.0
    # Time between the poses of the published Path [s]; at most 1000000 poses in all. (range
    #   [0.001, 10]; read-only)
    path_period: 0.1
    # Trajectory time origin on the node clock [s]; negative: the first nonzero clock reading plus
    #   start_delay. (range [-inf, 1e+11]; read-only)
    start_time: -1.0
    # With a negative start_time: wait this long [s] after the first clock reading, so that the
    #   loop is up before the reference moves. (range [0, 3600]; read-only)
    start_delay: 2.0   # the loop is up before the reference moves (default 0.0)
    # Frame of the reference poses (REP 105). (read-only)
    frame_id: odom
    # Frame of the reference twist (REP 105). (read-only)
    child_frame_id: base_link
    # robot: wait for the first odometry on "odom" and move and turn the trajectory to start at its
    #   pose, heading included; fixed: the trajectory as given (a robot placed elsewhere starts off
    #   it). (one of robot, fixed; read-only)
    anchor: robot
