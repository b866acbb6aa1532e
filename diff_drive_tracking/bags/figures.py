"""
The paper's figures from analysed bags, rendered headless to PNG.

For each scenario, one curve per controller:

- ``<scenario>_trajectory.png``: the robot's path against the reference (cf. Fig. 3), the
  start and the end marked, each controller's RMSE (eq. 17) in the legend;
- ``<scenario>_error.png``: x and y error over time (cf. Figs. 4 and 6);
- ``<scenario>_velocity.png``: the commanded linear velocity with the reference's (cf.
  Figs. 5 and 7); the commanded angular velocity minus the reference's (the command itself
  is a band of noise around it that would hide the reference); and, when the bag names the
  base, the faster wheel's speed against the wheel limit.

- ``<scenario>_actuators.png``: the dead time and lag the controller's latency
  compensation used over the run, where the bag's tracking_error carries them and they
  changed (identified while tracking).

- ``<scenario>_wheels.png``: on a base that reports its wheels' torques (joint_states with
  efforts: the physics engine, a base driver), each wheel's torque against the servo's
  limit when the bag names it, and the slip: the wheel's rate times its nominal radius
  less the ground speed where it touches the floor (from the ground truth), left and right.

``ddt identify --plots`` writes ``identification.png``: the measured speed of each axis
against the fitted model's (:func:`write_identification_figure`).

Disturbance onsets (from the scenario kept in the bag) are marked with vertical lines.
"""

from collections import defaultdict
from pathlib import Path
from typing import Dict, List, Sequence

import numpy as np

from .analysis import BagRun
from ..core import identification as ident
from ..core.laws import LAW_LABELS
from ..core.model import Twist2D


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


def _rmse_label(run: BagRun) -> str:
    m = run.metrics
    return f'{_curve_label(run)}: RMSE x {1e3 * m.rmse_x:.1f} mm, y {1e3 * m.rmse_y:.1f} mm'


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
        written.append(_trajectory_figure(plt, name, group, reference,
                                          directory / f'{name}_trajectory.png'))
        written.append(_error_figure(plt, name, group, events,
                                     directory / f'{name}_error.png'))
        written.append(_velocity_figure(plt, name, group, reference, events,
                                        directory / f'{name}_velocity.png'))
        actuators = [(run, _actuators_over_time(run, reference[0].t)) for run in group]
        actuators = [(run, a) for run, a in actuators if a is not None]
        if actuators:
            written.append(_actuator_figure(plt, name, actuators,
                                            directory / f'{name}_actuators.png'))
        wheels = [(run, run.record.wheels_over_time(run.geometry)) for run in group
                  if run.geometry is not None]
        wheels = [(run, w) for run, w in wheels if w is not None and np.isfinite(w[1]).any()]
        if wheels:
            written.append(_wheel_figure(plt, name, wheels, events,
                                         directory / f'{name}_wheels.png'))
    return written


def _trajectory_figure(plt, name: str, group: Sequence[BagRun], reference,
                       path: Path) -> Path:
    """Draw the reference and every run's path in the plane."""
    fig, ax = plt.subplots(figsize=(6.5, 6.5), layout='constrained')
    ax.plot([r.x for r in reference], [r.y for r in reference], 'k--', linewidth=1.2,
            label='reference')
    ax.plot(reference[0].x, reference[0].y, 'ko', markersize=7, label='start')
    ax.plot(reference[-1].x, reference[-1].y, 'ks', markersize=7, fillstyle='none',
            label='end')
    for run in group:
        _, poses = run.record.actual()
        ax.plot(poses[:, 0], poses[:, 1], linewidth=1.0, label=_rmse_label(run))
    ax.set(xlabel='x [m]', ylabel='y [m]', title=f'{name}: trajectory')
    ax.set_aspect('equal', adjustable='datalim')
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize='small')
    return _save(plt, fig, path)


def _error_figure(plt, name: str, group: Sequence[BagRun], events: Sequence[float],
                  path: Path) -> Path:
    """Draw each run's x and y error over time, the disturbances marked."""
    fig, (ax_x, ax_y) = plt.subplots(2, 1, figsize=(8.0, 6.0), sharex=True,
                                     layout='constrained')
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
    return _save(plt, fig, path)


def _velocity_figure(plt, name: str, group: Sequence[BagRun], reference,
                     events: Sequence[float], path: Path) -> Path:
    """Draw the commanded speed, the yaw rate off the reference's, and the faster wheel."""
    ref_t = np.array([r.t for r in reference]) - reference[0].t
    geometry = group[0].geometry
    panels = 3 if geometry is not None else 2
    fig, axes = plt.subplots(panels, 1, figsize=(8.0, 2.6 * panels + 0.8), sharex=True,
                             layout='constrained')
    ax_v, ax_w = axes[0], axes[1]
    ax_v.plot(ref_t, [r.speed for r in reference], 'k--', linewidth=1.2, label='reference')
    ref_omega = np.array([r.angular_rate for r in reference])
    ax_w.axhline(0.0, color='k', linestyle='--', linewidth=1.2, label='reference')
    for run in group:
        t, v, omega = run.record.commands_over_time()
        ax_v.plot(t, v, linewidth=1.0, label=_curve_label(run))
        ax_w.plot(t, omega - np.interp(t, ref_t, ref_omega), linewidth=1.0,
                  label=_curve_label(run))
        if geometry is not None:
            wheels = [geometry.wheel_speeds(Twist2D(a, b)) for a, b in zip(v, omega)]
            fastest = [max(abs(left), abs(right)) for left, right in wheels]
            axes[2].plot(t, fastest, linewidth=1.0, label=_curve_label(run))
    labels = [(ax_v, 'v [m/s]'), (ax_w, 'omega - omega_ref [rad/s]')]
    if geometry is not None:
        if np.isfinite(geometry.max_wheel_speed):
            axes[2].axhline(geometry.max_wheel_speed, color='r', linestyle='--',
                            linewidth=1.2, label='wheel limit')
        labels.append((axes[2], 'faster wheel [rad/s]'))
    for ax, label in labels:
        _mark_events(ax, events)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    ax_v.set_title(f'{name}: commanded velocity')
    axes[-1].set_xlabel('t [s]')
    for ax in axes[::2]:
        ax.legend(fontsize='small')     # the speed's, and the wheels' when drawn
    return _save(plt, fig, path)


def _wheel_figure(plt, name: str, wheels, events: Sequence[float], path: Path) -> Path:
    """Draw each wheel's torque and slip over the run (a base that reports torques)."""
    fig, axes = plt.subplots(2, 2, figsize=(11.0, 6.0), sharex=True, layout='constrained')
    limits = {run.torque_limit for run, _ in wheels if run.torque_limit is not None}
    for run, (t, torques, rolled, ground) in wheels:
        for side in (0, 1):
            axes[0, side].plot(t, torques[:, side], linewidth=1.0, label=_curve_label(run))
            axes[1, side].plot(t, 1e3 * (rolled[:, side] - ground[:, side]), linewidth=1.0,
                               label=_curve_label(run))
    for side, wheel in enumerate(('left', 'right')):
        for limit in limits:
            for sign in (1.0, -1.0):
                axes[0, side].axhline(sign * limit, color='r', linestyle='--', linewidth=1.2,
                                      label='torque limit' if sign > 0 else None)
        axes[0, side].set(ylabel='torque [N m]', title=f'{name}: {wheel} wheel')
        axes[1, side].set(ylabel='r w - ground speed [mm/s]', xlabel='t [s]')
        for ax in axes[:, side]:
            _mark_events(ax, events)
            ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize='small')
    return _save(plt, fig, path)


def _actuators_over_time(run: BagRun, start: float):
    """Return (times [s] from ``start``, dead time, lag) the controller used, or None."""
    errors = run.record.errors
    stamps = sorted(errors)
    if not stamps or 'actuator_dead_time' not in errors[stamps[0]]:
        return None     # a bag of a controller that did not publish them
    dead = np.array([errors[s]['actuator_dead_time'] for s in stamps])
    tau = np.array([errors[s]['actuator_time_constant'] for s in stamps])
    if np.ptp(dead) == 0.0 and np.ptp(tau) == 0.0:
        return None     # nothing was identified (the values held throughout)
    return np.array(stamps) - start, dead, tau


def _actuator_figure(plt, name: str, actuators, path: Path) -> Path:
    """Draw the dead time and lag in force over the run (identified while tracking)."""
    fig, (ax_d, ax_t) = plt.subplots(2, 1, figsize=(8.0, 5.0), sharex=True,
                                     layout='constrained')
    for run, (t, dead, tau) in actuators:
        ax_d.plot(t, 1e3 * dead, linewidth=1.0, label=_curve_label(run))
        ax_t.plot(t, 1e3 * tau, linewidth=1.0, label=_curve_label(run))
    ax_d.set(ylabel='dead time [ms]', title=f'{name}: the base as the controller sees it')
    ax_t.set(ylabel='lag [ms]', xlabel='t [s]')
    for ax in (ax_d, ax_t):
        ax.grid(True, alpha=0.3)
    ax_d.legend(fontsize='small')
    return _save(plt, fig, path)


def _save(plt, fig, path: Path) -> Path:
    fig.savefig(path, dpi=100)   # the layout is constrained: labels are never clipped
    plt.close(fig)
    return path


def write_identification_figure(run, directory) -> Path:
    """
    Write ``identification.png``: each axis's measured speed against the fitted model's.

    The measured speed is the odometry's mean over each window the fit compares; the
    model's is K x(t - d) of the fit, drawn with the command (:mod:`..core.identification`).

    :param run: a :class:`.identification.BagIdentification`
    :return: the path written
    """
    plt = _pyplot()
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(2, 1, figsize=(10.0, 6.5), sharex=True, layout='constrained')
    origin = run.linear.command_t[0]
    for ax, data, fit in zip(axes, (run.linear, run.angular), run.result.fits):
        unit = ident.UNITS[data.axis]
        ax.step(data.command_t - origin, data.command, where='post', color='0.6',
                linewidth=0.8, label='command')
        t, speed = ident.measured_speed(data)
        ax.plot(t - origin, speed, linewidth=1.0, label='measured (odometry)')
        if fit.excited:
            ax.plot(t - origin, ident.model_speed(data, fit, t), '--', linewidth=1.0,
                    label=f'model: d {1e3 * fit.dead_time:.1f} ms, tau '
                          f'{1e3 * fit.time_constant:.1f} ms, K {fit.gain:.3f}')
        else:
            ax.set_title(f'{data.axis}: not excited enough to fit', fontsize='small')
        ax.set_ylabel(f'{data.axis} [{unit}]')
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize='small')
    axes[0].set_title(f'{run.path.name}: identification')
    axes[-1].set_xlabel('t [s] from the first command')
    return _save(plt, fig, directory / 'identification.png')
