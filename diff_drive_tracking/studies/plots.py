"""
The figures of the studies that run many simulations (Monte Carlo, benchmark), headless PNG.

- :func:`write_spread_figure`: box plots of a metric over runs, one box per law;
- :func:`write_overlay_figure`: one scenario's runs of several laws, paths and errors.

Only matplotlib and numpy: these figures need no bag (the bags' own figures are
:mod:`..bags.figures`).
"""

from pathlib import Path
from typing import Dict, Tuple

import numpy as np


def _pyplot():
    import matplotlib
    matplotlib.use('Agg')   # headless: no display needed
    import matplotlib.pyplot as plt
    return plt


def write_spread_figure(path, title: str, columns: Dict[str, Dict[str, np.ndarray]]) -> Path:
    """
    Write box plots of run metrics, one panel per metric, one box per label (a law).

    :param path: the PNG to write (its directory is created)
    :param title: the figure's title
    :param columns: metric name -> label -> values over the runs [m]
    :return: the path written
    """
    plt = _pyplot()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(1, len(columns), figsize=(4.0 * len(columns), 4.0),
                             layout='constrained', squeeze=False)
    for ax, (metric, by_label) in zip(axes[0], columns.items()):
        labels = list(by_label)
        ax.boxplot([1e3 * np.asarray(by_label[k]) for k in labels], whis=(5, 95),
                   showmeans=True)
        ax.set_xticks(range(1, len(labels) + 1), labels)
        ax.set_ylabel(f'{metric} [mm]')
        ax.set_yscale('log')
        ax.grid(True, which='both', alpha=0.3)
    fig.suptitle(title)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def write_overlay_figure(path, title: str, reference: Tuple[np.ndarray, np.ndarray],
                         curves: Dict[str, Tuple[np.ndarray, np.ndarray, np.ndarray,
                                                 np.ndarray]]) -> Path:
    """
    Write one scenario's runs of several laws: paths on the reference, errors over time.

    :param path: the PNG to write (its directory is created)
    :param reference: the reference path (x, y) [m]
    :param curves: label -> (x, y, t, position error), [m] and [s]
    :return: the path written
    """
    plt = _pyplot()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig, (ax_path, ax_error) = plt.subplots(1, 2, figsize=(12.0, 5.0), layout='constrained')
    ax_path.plot(*reference, color='k', linestyle='--', linewidth=1.5, label='reference')
    for label, (x, y, t, error) in curves.items():
        ax_path.plot(x, y, linewidth=1.0, label=label)
        ax_error.plot(t, 1e3 * np.maximum(error, 1e-5), linewidth=1.0, label=label)
    ax_path.set_aspect('equal', adjustable='datalim')
    ax_path.set_xlabel('x [m]')
    ax_path.set_ylabel('y [m]')
    ax_path.legend(fontsize=8)
    ax_error.set_yscale('log')
    ax_error.set_xlabel('t [s]')
    ax_error.set_ylabel('position error [mm]')
    ax_error.grid(True, which='both', alpha=0.3)
    ax_error.legend(fontsize=8)
    fig.suptitle(title)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
