"""
The batch form of a law that has no array arithmetic: its scalar step, run by run.

The MPC solves a QP per run and cycle, and Regulated Pure Pursuit walks a path per run;
neither gains from arrays over the runs. :func:`start_batch` and :func:`step_batch` give
them the interface of the batch core (:mod:`..batch`) all the same: each run keeps its own
memory, and each cycle every run takes one step of the scalar law with its own parameters,
the same call the tracker makes, so that a run of the batch equals its scalar run.
"""

from dataclasses import replace
import functools
import math
from typing import NamedTuple, Sequence, Tuple

import numpy as np

from .base import MeasuredState, Preview, TrackingLaw
from .feedforward_feedback import ControllerConfig
from ..model import Pose2D
from ..trajectories import ReferenceSample


class LoopMemory(NamedTuple):
    """The memories of N runs of a scalar law."""

    v: np.ndarray       # [m/s] the speed each run sent last (checked by the batch core)
    runs: np.ndarray    # object array: each run's own memory, None to start afresh


def start_batch(x: np.ndarray, theta: np.ndarray, v: np.ndarray) -> LoopMemory:
    """Return the memory with which every run starts (the law starts at its first step)."""
    return LoopMemory(v.copy(), np.full(x.shape, None, dtype=object))


@functools.lru_cache(maxsize=256)
def _law(config: ControllerConfig) -> TrackingLaw:
    from . import make_law     # the package's factory (it imports this module's users)
    return make_law(config)


@functools.lru_cache(maxsize=4096)
def _configured(config: ControllerConfig, names: Tuple[str, ...],
                values: Tuple[float, ...]) -> ControllerConfig:
    return replace(config, parameters=replace(config.parameters, **dict(zip(names, values))))


def step_batch(config: ControllerConfig, names: Sequence[str],
               gains: Tuple[np.ndarray, ...], x, y, theta, v, reference: ReferenceSample,
               memory: LoopMemory, dt: float, preview: Preview):
    """
    Run the scalar law of ``config`` for each of N runs.

    :param names: the law's parameters that ``gains`` give per run
    :return: v [m/s], omega [rad/s] (NaN for a run whose law failed) and the new memories
    """
    n = len(x)
    out_v, out_omega = np.empty(n), np.empty(n)
    runs = memory.runs.copy()
    for i in range(n):
        run = _configured(config, tuple(names), tuple(float(g[i]) for g in gains))
        law = _law(run)
        measured = MeasuredState(Pose2D(float(x[i]), float(y[i]), float(theta[i])),
                                 float(v[i]))
        try:
            kept = runs[i] if runs[i] is not None else law.start(measured)
            out = law.step(measured, reference, kept, dt, preview)
            out_v[i], out_omega[i] = out.command
            runs[i] = out.memory
        except (ValueError, ArithmeticError):
            out_v[i] = out_omega[i] = math.nan
            runs[i] = None
    return out_v, out_omega, LoopMemory(np.where(np.isfinite(out_v), out_v, 0.0), runs)
