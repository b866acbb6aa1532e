# recorder: every topic of a run, to a rosbag2 MCAP bag under bags/ (give -p output:=bags/my_run).
# For a lockstep run also set use_sim_time: true and subscribe_last: [odom], and give the simulator
# lockstep_wait_for: [recorder] (it then starts once the recorder hears everything).
#   ros2 run diff_drive_tracking recorder --ros-args --params-file config/recorder.yaml
# Generated from the schema (diff_drive_tracking/core/parameters) by `ddt parameters --write`:
# edit the schema, not this file; a test holds the two equal.
/**/recorder:   # any namespace (-r __ns:=/robot1); a bare name applies only at the root
  ros__parameters:
    # Topics to record; relative names follow the namespace and remapping. A topic without
    #   publishers is recorded from when one appears. (read-only)
    topics: [/clock, reference/path, reference/odom, reference/accel, odom, ground_truth, cmd_vel, tracking_error, joint_states]
    # Bag directory to create (must not exist); empty for bags/rosbag2_<date>-<time> in the working
    #   directory. (read-only)
    output: ''
    # Topics subscribed to only once every other listed topic is (lockstep: the simulator's odom,
    #   so that it starts only when the recorder hears everything). (read-only)
    # subscribe_last: []   # give a list of strings, or leave it out
    # Scenario file or name of the run, kept in the bag (custom_data) so that analysis can name the
    #   run and mark its disturbances. (read-only)
    scenario: ''
    # The controller's law in this run, kept in the bag (the value of the controller's law
    #   parameter; empty if unknown). (read-only)
    law: ''
    # Subscription queue [messages]; too small loses messages, unreported, when the recorder falls
    #   behind. (range [1, 1e+06]; read-only)
    queue_depth: 10000
    # Hand written data to the operating system this often [s, wall time]; a SIGKILL loses at most
    #   this much. (range (0, 60]; read-only)
    flush_period: 0.2
    # Look for publishers of the listed topics this often [s, wall time]. (range (0, 60]; read-
    #   only)
    discovery_period: 0.1
