"""Paper 003's experiment (003_13855e38aa0055aa.txt §IV-V) over the `paper003` scene, in lock-step.

Every trial of Table II is run twice, with the reactive controller and with the paper's
non-reactive baseline, each in a fresh world on its own seed (derived from the run's seed and the
trial's identity, never from the order of execution), in ``workers`` processes. The results are
sorted by trial, so one seed gives the same summary for any number of workers.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import dataclasses
import json
import multiprocessing
import signal
import sys
from collections.abc import Generator, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from graspio.control.regrasp.config import GraspConfig
from graspio.control.regrasp.grasp import NonReactiveGrasp, ReactiveGrasp
from graspio.control.regrasp.report import GraspReport
from graspio.drivers.interfaces import Arm, Clock, Gripper, TactilePadSensor
from graspio.emulators.world.scene import Scene, load_scene
from graspio.tools.regrasp_trials import (
    CONFIGS,
    OBJECTS,
    TABLE_II_COUNTS,
    TrialResult,
    TrialSpec,
    run_trial,
)
from tqdm import tqdm

SCENE = "paper003"
PR_SET_PDEATHSIG = 1
tqdm.monitor_interval = 0  # no monitor thread: the bar is updated on every finished grasp
ACTIVE_RTOL = 0.05
"""A grid cell counts as active at >= 0.95 x the mean: the paper's ">= 1" with a margin for
the pads' noise, without which a uniformly covered pad reads as a spurious shift (control/regrasp
correction.py)."""


def grasp_config() -> GraspConfig:
    return GraspConfig(active_rtol=ACTIVE_RTOL)


def run_grasp(
    gripper: Gripper, pads: TactilePadSensor, arm: Arm, clock: Clock, reactive: bool
) -> GraspReport:
    """One grasp with paper 003's controller, or its non-reactive baseline."""
    cls = ReactiveGrasp if reactive else NonReactiveGrasp
    return cls(gripper, pads, arm, clock, grasp_config()).run()


@dataclass(frozen=True, slots=True)
class TrialRecord:
    """What the report keeps of a trial (small, so workers can send it back)."""

    obj: str
    config: str
    index: int
    reactive: bool
    success: bool
    lift_mm: float
    between_pads: bool
    outcome: str
    shift_y_mm: float
    shift_z_mm: float
    beta_deg: float
    correction: tuple[float, float, float] | None
    """(dy mm, dz mm, beta deg) the controller moved by."""
    contact_maps: tuple[list[list[float]], list[list[float]]] | None
    final_maps: tuple[list[list[float]], list[list[float]]] | None
    sim_s: float

    @property
    def key(self) -> tuple[int, int, int, int]:
        return (
            OBJECTS.index(self.obj),
            [c.name for c in CONFIGS].index(self.config),
            self.index,
            int(self.reactive),
        )


def record_maps(maps: Any) -> tuple[list[list[float]], list[list[float]]] | None:
    if maps is None:
        return None
    return (np.asarray(maps.left).tolist(), np.asarray(maps.right).tolist())


def record(result: TrialResult) -> TrialRecord:
    report: GraspReport = result.report
    c = report.correction
    spec = result.spec
    return TrialRecord(
        obj=spec.obj,
        config=spec.config,
        index=spec.index,
        reactive=spec.reactive,
        success=result.success,
        lift_mm=round(result.lift_mm, 2),
        between_pads=result.between_pads,
        outcome=report.outcome.name,
        shift_y_mm=round(result.shift_y_mm, 2),
        shift_z_mm=round(result.shift_z_mm, 2),
        beta_deg=round(result.beta_deg, 2),
        correction=None
        if c is None or report.move is None
        else (round(c.dy_mm, 2), round(c.dz_mm, 2), round(float(np.degrees(c.beta_rad)), 2)),
        contact_maps=record_maps(report.contact_maps) if spec.reactive else None,
        final_maps=record_maps(report.final_maps) if spec.reactive else None,
        sim_s=round(result.sim_s, 3),
    )


def trial_specs(
    seed: int,
    trials: int | None,
    *,
    objects: Iterable[str] | None = None,
    configs: Iterable[str] | None = None,
) -> list[TrialSpec]:
    """Table II's trials (``trials`` None) or ``trials`` per cell, n/a cells skipped; both arms.
    ``objects`` and ``configs`` keep only those (all by default)."""
    keep_obj = set(OBJECTS if objects is None else objects)
    keep_cfg = {c.name for c in CONFIGS} if configs is None else set(configs)
    unknown = sorted((keep_obj - set(OBJECTS)) | (keep_cfg - {c.name for c in CONFIGS}))
    if unknown:
        raise ValueError(f"unknown object(s) or configuration(s): {', '.join(unknown)}")
    specs: list[TrialSpec] = []
    for obj in OBJECTS:
        if obj not in keep_obj:
            continue
        for config in CONFIGS:
            if config.name not in keep_cfg:
                continue
            count = TABLE_II_COUNTS[(obj, config.name)]
            if count == 0:
                continue
            n = count if trials is None else trials
            for reactive in (True, False):
                specs.extend(TrialSpec(obj, config.name, i, reactive, seed) for i in range(n))
    return specs


_scene_cache: dict[str, Scene] = {}


def _run_one(spec: TrialSpec) -> TrialRecord:
    scene = _scene_cache.get(SCENE)
    if scene is None:
        scene = _scene_cache[SCENE] = load_scene(SCENE)
    return record(run_trial(scene, spec, run_grasp))


class Interrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM during `run_trials`: the workers are gone; ``records`` are the trials
    finished by then, sorted by trial."""

    def __init__(self, records: list[TrialRecord]) -> None:
        super().__init__(f"interrupted after {len(records)} trial(s)")
        self.records = records


def slim(rec: TrialRecord) -> dict[str, Any]:
    """A record without its tactile maps: what trials.json and the journal keep."""
    return {k: v for k, v in dataclasses.asdict(rec).items() if not k.endswith("_maps")}


def run_trials(
    specs: Iterable[TrialSpec],
    *,
    workers: int = 1,
    progress: bool = True,
    journal: Path | None = None,
) -> list[TrialRecord]:
    """Run ``specs`` (in ``workers`` processes when > 1); records sorted by trial. Each finished
    record is appended to ``journal`` (JSON lines) at once, so a run that is killed keeps it.
    KeyboardInterrupt (Ctrl-C, or SIGTERM as ``graspio`` maps it) stops every worker and raises
    `Interrupted` with the records finished so far."""
    todo = list(specs)
    bar = tqdm(
        total=len(todo),
        desc="grasps",
        unit="grasp",
        file=sys.stderr,
        disable=not progress,
        dynamic_ncols=True,
    )
    records: list[TrialRecord] = []
    with contextlib.ExitStack() as stack:
        stack.callback(bar.close)
        log = None if journal is None else stack.enter_context(journal.open("w", encoding="utf-8"))
        results = stack.enter_context(contextlib.closing(_results(todo, workers)))
        try:
            for rec in results:
                records.append(rec)
                if log is not None:
                    log.write(json.dumps(slim(rec), ensure_ascii=False) + "\n")
                    log.flush()
                bar.update(1)
        except KeyboardInterrupt:
            raise Interrupted(sorted(records, key=lambda r: r.key)) from None
    return sorted(records, key=lambda r: r.key)


def _worker_init() -> None:
    """In each worker: Ctrl-C at the terminal reaches the whole process group, but only the
    parent acts on it (it terminates the pool), so workers ignore SIGINT and print no
    traceback; SIGTERM (the parent's terminate) kills them at once; and a worker whose parent
    dies without terminating it (SIGKILL) is sent SIGTERM by the kernel (Linux)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


def _results(todo: list[TrialSpec], workers: int) -> Generator[TrialRecord, None, None]:
    if workers <= 1:
        for spec in todo:
            yield _run_one(spec)
        return
    # fork: the parent holds no pybullet connection and runs no other thread (tqdm's monitor is
    # off), and unlike spawn it leaves no resource-tracker process behind. multiprocessing.Pool,
    # not ProcessPoolExecutor: its terminate() ends the workers at once on an interrupt, where
    # the executor would wait for the trials under way.
    context = multiprocessing.get_context("fork")
    pool = context.Pool(min(workers, len(todo)) or 1, initializer=_worker_init)
    try:
        yield from pool.imap_unordered(_run_one, todo, chunksize=1)
        pool.close()
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()
