"""
The recorder's parameters (the schema): what it records, where, and how often it flushes.

``config/recorder.yaml`` and the README's table are generated from :data:`SPECS`, as the
other nodes' are (:mod:`...boundary.parameter_files`).
"""

from ..schema import Spec

RUN_TOPICS = ('/clock', 'reference/path', 'reference/odom', 'reference/accel', 'odom',
              'ground_truth', 'cmd_vel', 'tracking_error', 'joint_states')

# Every parameter is read once at start-up, so all are read-only.
SPECS = (
    Spec('topics', RUN_TOPICS, 'Topics to record; relative names follow the namespace and '
         'remapping. A topic without publishers is recorded from when one appears.',
         read_only=True),
    Spec('output', '', 'Bag directory to create (must not exist); empty for '
         'bags/rosbag2_<date>-<time> in the working directory.', read_only=True),
    Spec('subscribe_last', (), 'Topics subscribed to only once every other listed topic is '
         "(lockstep: the simulator's odom, so that it starts only when the recorder hears "
         'everything).', read_only=True),
    Spec('scenario', '', 'Scenario file or name of the run, kept in the bag (custom_data) '
         'so that analysis can name the run and mark its disturbances.', read_only=True),
    Spec('law', '', "The controller's law in this run, kept in the bag (the value of the "
         "controller's law parameter; empty if unknown).", read_only=True),
    Spec('queue_depth', 10_000, 'Subscription queue [messages]; too small loses messages, '
         'unreported, when the recorder falls behind.', 1, 1_000_000, read_only=True,
         unit='messages'),
    Spec('flush_period', 0.2, 'Hand written data to the operating system this often [s, '
         'wall time]; a SIGKILL loses at most this much.', 0.0, 60.0, read_only=True,
         exclusive_minimum=True, unit='s'),
    Spec('discovery_period', 0.1, 'Look for publishers of the listed topics this often '
         '[s, wall time].', 0.0, 60.0, read_only=True, exclusive_minimum=True, unit='s'),
)
