"""
The paper's figures from analysed bags, rendered headless to PNG.

For each scenario, one curve per controller:

- ``<scenario>_trajectory.png``: the robot's path against the reference (cf. Fig. 3);
- ``<scenario>_error.png``: x and y error over time (cf. Figs. 4 and 6);
- ``<scenario>_velocity.png``: commanded linear and angular velocity over time, with the
  reference's (cf. Figs. 5 and 7).

Disturbance onsets (from the scenario kept in the bag) are marked with vertical lines.
"""

from collections import defaultdict
from pathlib import Path
from typing import Dict, List, Sequence

import numpy as np

from .analysis import BagRun
from ..core.laws import LAW_LABELS


def _pyplot():
    import matplotlib
    matplotlib.use('Agg')   # headless: no display needed
    import matplotlib.pyplot as plt
    return plt


def _mark_events(axes, times: Sequence[float]) -> None:
    for k, t in enumerate(times):
        axes.axvline(t, color='0.5', linestyle=':', linewidth=1.0,
                     label='disturbance' if k == 0 else None)


def _group(runs: Sequence[BagRun]) -> Dict[str, List[BagRun]]:
    groups: Dict[str, List[BagRun]] = defaultdict(list)
    for run in runs:
        groups[run.scenario or run.path.name].append(run)
    return groups


def _curve_label(run: BagRun) -> str:
    return LAW_LABELS[run.law] if run.law is not None else run.path.name


def write_figures(runs: Sequence[BagRun], directory) -> List[Path]:
    """
    Write the three figures of every scenario among ``runs`` into ``directory``.

    :return: the paths written
    """
    plt = _pyplot()
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, group in _group(runs).items():
        events = group[0].event_times
        reference = group[0].record.reference_samples()
        ref_t = np.array([r.t for r in reference]) - reference[0].t

        fig, ax = plt.subplots(figsize=(6.0, 6.0))
        ax.plot([r.x for r in reference], [r.y for r in reference], 'k--', linewidth=1.2,
                label='reference')
        for run in group:
            _, poses = run.record.actual()
            ax.plot(poses[:, 0], poses[:, 1], linewidth=1.0, label=_curve_label(run))
        ax.set(xlabel='x [m]', ylabel='y [m]', title=f'{name}: trajectory')
        ax.set_aspect('equal', adjustable='datalim')
        ax.grid(True, alpha=0.3)
        ax.legend()
        written.append(_save(plt, fig, directory / f'{name}_trajectory.png'))

        fig, (ax_x, ax_y) = plt.subplots(2, 1, figsize=(8.0, 6.0), sharex=True)
        for run in group:
            t, error = run.record.errors_over_time()
            ax_x.plot(t, error.x, linewidth=1.0, label=_curve_label(run))
            ax_y.plot(t, error.y, linewidth=1.0, label=_curve_label(run))
        for ax, axis in ((ax_x, 'x'), (ax_y, 'y')):
            _mark_events(ax, events)
            ax.set_ylabel(f'{axis} - {axis}_ref [m]')
            ax.grid(True, alpha=0.3)
        ax_x.set_title(f'{name}: tracking error')
        ax_y.set_xlabel('t [s]')
        ax_x.legend()
        written.append(_save(plt, fig, directory / f'{name}_error.png'))

        fig, (ax_v, ax_w) = plt.subplots(2, 1, figsize=(8.0, 6.0), sharex=True)
        ax_v.plot(ref_t, [r.speed for r in reference], 'k--', linewidth=1.2,
                  label='reference')
        ax_w.plot(ref_t, [r.angular_rate for r in reference], 'k--', linewidth=1.2,
                  label='reference')
        for run in group:
            t, v, omega = run.record.commands_over_time()
            ax_v.plot(t, v, linewidth=1.0, label=_curve_label(run))
            ax_w.plot(t, omega, linewidth=1.0, label=_curve_label(run))
        for ax, label in ((ax_v, 'v [m/s]'), (ax_w, 'omega [rad/s]')):
            _mark_events(ax, events)
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
        ax_v.set_title(f'{name}: commanded velocity')
        ax_w.set_xlabel('t [s]')
        ax_v.legend()
        written.append(_save(plt, fig, directory / f'{name}_velocity.png'))
    return written


def _save(plt, fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
