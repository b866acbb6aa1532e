"""
The boundary: the core's values to and from what the outside world writes.

- :mod:`.conversions`: ROS messages <-> core value types (the only module that knows
  message field paths; it reads rclpy messages and messages read back from a bag alike);
- :mod:`.scenario_file`: scenario YAML files -> :class:`~..core.scenario.Scenario`.

Imports the core only; no rclpy, so the bag analysis can use it without a ROS graph.
"""
