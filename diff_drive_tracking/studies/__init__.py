"""
The studies that the ``ddt`` commands run, made of the floors below.

- :mod:`.experiment`: launch-free runs of the nodes, and the paper's recorded experiment;
- :mod:`.calibration`: the disturbance magnitudes that reproduce the paper's FF row;
- :mod:`.table`: the paper's Table 1 beside ours;
- :mod:`.montecarlo`, :mod:`.tune`, :mod:`.benchmark`: many runs at once on the batch
  runner (the spread of the error, gain search, the race of the laws); :mod:`.plots`:
  their figures.

May import every floor below (core, boundary, bags, nodes); only the CLI imports it.
"""
