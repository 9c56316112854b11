"""``graspio bench runner``: the experiment runner's trials per second, locally and on Ray.

The same small set of paper 003 re-grasp trials (object o0, one configuration each of z, y and
beta, both arms: 6 grasps) runs on the ``local`` engine and on the ``ray`` engine (a local Ray
with the same number of CPUs, started and stopped by the bench), each timed from the call to
the last record, Ray's start-up included: that is what a user of ``--engine ray`` waits for.
``ray.init`` and ``ray.shutdown`` are also timed alone, and the bench checks that both engines
gave the same records. ``ray_overhead_ratio`` is local wall / ray wall (below 1: Ray slower).

What dominates Ray's extra time is named from the figures: its start-up (ray.init: the GCS,
the raylet, the object store), the first trial in each fresh Ray worker (importing graspio and
pybullet, loading the scene: the local pool's forked workers inherit the imports), or
serialisation (the pickled trial and record, timed here: a few kB, well under a millisecond).
"""

from __future__ import annotations

import argparse
import pickle
import time
from typing import Any

from graspio.tools import runner
from graspio.tools.console import progress
from graspio.tools.regrasp_experiment import experiment, run_one, trial_specs
from graspio.tools.runner_engines import Engine, LocalEngine, RayEngine, import_ray

OBJECTS = ("o0",)
CONFIGS = ("z 10 %", "y 10 %", "β 10°")


def _timed(engine: Engine, planned: runner.Experiment[Any]) -> tuple[float, runner.Outcome]:
    started = time.perf_counter()
    outcome = runner.run(planned, engine, journal=None, progress=False)
    return time.perf_counter() - started, outcome


def _serialisation_s(planned: runner.Experiment[Any], record: dict[str, Any]) -> float:
    """Pickling and unpickling one trial and one record, per trial (what Ray moves)."""
    spec = planned.trials[0]
    rounds = 200
    started = time.perf_counter()
    for _ in range(rounds):
        pickle.loads(pickle.dumps((run_one, planned.key(spec), spec)))
        pickle.loads(pickle.dumps(record))
    return (time.perf_counter() - started) / rounds


def _dominant(ray_wall: float, local_wall: float, init_s: float, ser_s: float, n: int) -> str:
    extra = ray_wall - local_wall
    if extra <= 0:
        return (
            f"ray was not slower (ray.init {init_s:.2f} s was covered by its scheduling); "
            f"serialisation {1000 * ser_s * n:.2f} ms for all trials"
        )
    rest = extra - init_s
    parts = {
        "Ray start-up (ray.init)": init_s,
        "fresh Ray workers (imports, scene load, scheduling)": max(rest, 0.0),
        "serialisation": ser_s * n,
    }
    top = max(parts, key=lambda k: parts[k])
    shares = ", ".join(f"{k} {v:.2f} s" for k, v in parts.items())
    return f"{top} dominates ray's extra {extra:.2f} s: {shares}"


def measure(args: argparse.Namespace) -> dict[str, Any]:
    try:
        ray = import_ray()
    except RuntimeError as err:
        raise SystemExit(f"graspio bench runner: {err}") from None
    specs = trial_specs(0, 1, objects=OBJECTS, configs=CONFIGS)
    planned = experiment(specs, seed=0, trials=1)
    n = len(specs)
    progress(f"local engine, {args.workers} worker(s): {n} trials")
    local_wall, local = _timed(LocalEngine(args.workers), planned)
    progress(f"local: {local_wall:.1f} s; ray engine, {args.workers} CPU(s)")
    engine = RayEngine(args.workers)
    ray_wall, on_ray = _timed(engine, planned)
    progress(f"ray: {ray_wall:.1f} s (ray.init {engine.startup_s or 0:.1f} s)")
    assert not ray.is_initialized()
    init_s = engine.startup_s or 0.0
    ser_s = _serialisation_s(planned, next(iter(local.records.values())))
    trial_s = sorted(run["wall_s"] for run in local.runs.values())
    ray_trial_s = sorted(run["wall_s"] for run in on_ray.runs.values())
    return {
        "trials": n,
        "workers": args.workers,
        "trials_per_s_local": n / local_wall,
        "trials_per_s_ray": n / ray_wall,
        "ray_overhead_ratio": local_wall / ray_wall,
        "local_wall_s": local_wall,
        "ray_wall_s": ray_wall,
        "ray_init_s": init_s,
        "ray_shutdown_s": engine.shutdown_s,
        "ray_wall_after_init_s": ray_wall - init_s - (engine.shutdown_s or 0.0),
        "trial_wall_s_median_local": trial_s[len(trial_s) // 2],
        "trial_wall_s_max_local": trial_s[-1],
        "trial_wall_s_median_ray": ray_trial_s[len(ray_trial_s) // 2],
        "trial_wall_s_max_ray": ray_trial_s[-1],
        "serialisation_s_per_trial": ser_s,
        "same_records": local.records == on_ray.records,
        "note": _dominant(ray_wall, local_wall, init_s, ser_s, n),
        "ray_version": ray.__version__,
    }
