"""
The ROS 2 nodes and the plumbing they share.

Nodes (one module each, each a console script): :mod:`.controller`, :mod:`.simulator`,
:mod:`.trajectory_publisher`, :mod:`.recorder`, and :mod:`.replay` (run by ``ddt replay``).
Plumbing: :mod:`.parameters` (declared once, validated in one place), :mod:`.qos` (the
profiles, and graph <-> bag), :mod:`.node_main` (the Jazzy-form ``main``).

Imports the core, the boundary and the bags; nothing from the studies or the CLI.
"""
