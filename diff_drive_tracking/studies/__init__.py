"""
The studies that the ``ddt`` commands run, made of the floors below.

- :mod:`.experiment`: launch-free runs of the nodes, and the paper's recorded experiment;
- :mod:`.calibration`: the disturbance magnitudes that reproduce the paper's FF row;
- :mod:`.table`: the paper's Table 1 beside ours.

May import every floor below (core, boundary, bags, nodes); only the CLI imports it.
"""
