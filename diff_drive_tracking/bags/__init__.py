"""
Recorded runs: the rosbag2 MCAP format, reading, recovery, analysis and figures.

- :mod:`.bag`: write, read and recover rosbag2 directories with MCAP storage;
- :mod:`.analysis`: the metrics of a run (:class:`~.analysis.RunRecord`), live or from a
  bag;
- :mod:`.figures`: the paper's figures from analysed runs.

Imports the core and the boundary; no rclpy: a bag is analysed without a ROS graph.
"""
