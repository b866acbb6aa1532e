# recorder: every topic of a run, to a rosbag2 MCAP bag under bags/.
#   ros2 run diff_drive_tracking recorder --ros-args --params-file config/recorder.yaml \
#       -p output:=bags/my_run
# For a lockstep run also set use_sim_time: true and subscribe_last: [odom], and give the
# simulator lockstep_wait_for: [recorder] (it then starts once the recorder hears everything).
/**/recorder:   # any namespace (-r __ns:=/robot1): a bare name would apply only at the root
  ros__parameters:
    topics: ['/clock', reference/path, reference/odom, reference/accel, odom, ground_truth,
             cmd_vel, tracking_error]
    output: ''                    # '' for bags/rosbag2_<date>-<time> in the working directory
    scenario: ''                  # the run's scenario, kept in the bag for analysis
    law: ''                       # the controller's law (ff, fb, ff_fb), kept in the bag
    queue_depth: 10000            # [messages] per subscription
    flush_period: 0.2             # [s] a SIGKILL loses at most this much
    discovery_period: 0.1         # [s]
