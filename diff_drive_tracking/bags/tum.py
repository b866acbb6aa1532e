"""
A run's reference and driven trajectory in the TUM format, for evo and the SLAM tools.

One pose per line, ``timestamp tx ty tz qx qy qz qw``: the stamp in seconds as recorded
(the bag's clock), the position in metres in the odom frame, the heading as a unit
quaternion about z. ``evo_ape tum <run>_reference.tum <run>_actual.tum`` then compares them
by stamp; without alignment (no ``-a``), its translation RMSE is eq. (17)'s position RMSE,
sqrt(rmse_x^2 + rmse_y^2), over the poses it pairs.

The reference is every sample received (``reference/odom``), the driven trajectory every
pose of the run's actual source: the ground truth where the bag has it, else the odometry
(:class:`.analysis.RunRecord`).
"""

import math
from pathlib import Path
from typing import Iterable, Tuple

import numpy as np

from .analysis import BagRun


def tum_lines(stamps: Iterable[float], poses: Iterable[Tuple[float, float, float]]) -> str:
    """Return planar poses (x, y, heading) at stamps [s] as TUM text, one per line."""
    lines = []
    for t, (x, y, heading) in zip(stamps, poses):
        half = 0.5 * heading
        lines.append(f'{t:.9f} {x:.9f} {y:.9f} 0.0 0.0 0.0 {math.sin(half):.12f} '
                     f'{math.cos(half):.12f}')
    return '\n'.join(lines) + '\n'


def write_tum(run: BagRun, directory, name: str) -> Tuple[Path, Path]:
    """
    Write ``<name>_reference.tum`` and ``<name>_actual.tum`` of one run into ``directory``.

    :return: the two paths, reference first
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    references = run.record.reference_samples()
    stamps, poses = run.record.actual()
    reference = directory / f'{name}_reference.tum'
    actual = directory / f'{name}_actual.tum'
    reference.write_text(tum_lines([r.t for r in references],
                                   [(r.x, r.y, r.heading) for r in references]))
    actual.write_text(tum_lines(stamps.tolist(), np.asarray(poses).tolist()))
    return reference, actual
