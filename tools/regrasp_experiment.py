"""Paper 003's experiment (003_13855e38aa0055aa.txt §IV-V) over the `paper003` scene, in lock-step.

Every trial of Table II is run twice, with the reactive controller and with the paper's
non-reactive baseline, each in a fresh world on its own seed (derived from the run's seed and the
trial's identity, never from the order of execution), by the experiment runner
(`graspio.tools.runner`) on any engine. Each trial is a pure function of its spec and the
results are sorted by trial, so one seed gives the same summary for any engine and number of
workers.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from graspio.control.regrasp.config import GraspConfig
from graspio.control.regrasp.grasp import NonReactiveGrasp, ReactiveGrasp
from graspio.control.regrasp.report import GraspReport
from graspio.drivers.interfaces import Arm, Clock, Gripper, TactilePadSensor
from graspio.emulators.world.scene import Scene, load_scene
from graspio.tools import runner
from graspio.tools.regrasp_trials import (
    CONFIGS,
    OBJECTS,
    TABLE_II_COUNTS,
    TrialResult,
    TrialSpec,
    run_trial,
)
from graspio.tools.runner import Experiment, Outcome
from graspio.tools.runner_engines import Engine, LocalEngine

SCENE = "paper003"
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


def trial_key(spec: TrialSpec) -> str:
    """The trial's identity in the journal: object, configuration, index and arm."""
    return f"{spec.obj}/{spec.config}/{spec.index}/{'reactive' if spec.reactive else 'direct'}"


def run_one(spec: TrialSpec) -> dict[str, Any]:
    """One trial, as the runner's JSON-ready record (a pure function of the spec: the world,
    the controller and the seed are all the spec's). The scene is loaded once per worker."""
    scene = _scene_cache.get(SCENE)
    if scene is None:
        scene = _scene_cache[SCENE] = load_scene(SCENE)
    row: dict[str, Any] = json.loads(
        json.dumps(dataclasses.asdict(record(run_trial(scene, spec, run_grasp))))
    )
    return row


def from_row(row: dict[str, Any]) -> TrialRecord:
    """A `TrialRecord` back from its JSON row (JSON has lists where the record has tuples)."""
    c = row["correction"]
    contact, final = row["contact_maps"], row["final_maps"]
    return TrialRecord(
        **{
            **row,
            "correction": None if c is None else (c[0], c[1], c[2]),
            "contact_maps": None if contact is None else (contact[0], contact[1]),
            "final_maps": None if final is None else (final[0], final[1]),
        }
    )


def _in_order(values: Iterable[str]) -> list[str]:
    return list(dict.fromkeys(values))


def experiment(
    specs: Sequence[TrialSpec], *, seed: int, trials: int | None
) -> Experiment[TrialSpec]:
    """The runner's view of a run: its parameters (what a resume must match) and its trials."""
    params = {
        "scene": SCENE,
        "trials_per_cell": "table-ii" if trials is None else trials,
        "objects": _in_order(s.obj for s in specs),
        "configs": _in_order(s.config for s in specs),
        "active_rtol": ACTIVE_RTOL,
    }
    return Experiment(
        name="reactive-regrasp",
        params=params,
        seed=seed,
        trials=list(specs),
        key=trial_key,
        run=run_one,
        unit="grasp",
    )


def records_of(outcome: Outcome) -> list[TrialRecord]:
    """The outcome's records, sorted by trial as the report's tables read them."""
    return sorted((from_row(r) for r in outcome.records.values()), key=lambda r: r.key)


def slim(rec: TrialRecord) -> dict[str, Any]:
    """A record without its tactile maps: what trials.json keeps."""
    return {k: v for k, v in dataclasses.asdict(rec).items() if not k.endswith("_maps")}


def run_trials(
    specs: Sequence[TrialSpec],
    *,
    workers: int = 1,
    progress: bool = True,
    engine: Engine | None = None,
) -> list[TrialRecord]:
    """Run ``specs`` on ``engine`` (a local pool of ``workers`` by default), keeping nothing on
    disk; the records sorted by trial. For a journal and resume, use `graspio.tools.runner`."""
    seed = specs[0].seed if specs else 0
    chosen = LocalEngine(workers) if engine is None else engine
    outcome = runner.run(
        experiment(specs, seed=seed, trials=None), chosen, journal=None, progress=progress
    )
    return records_of(outcome)
