"""One experiment runner for every ``graspio experiment``.

An experiment is a list of trials, each a pure function of (the experiment, the trial's
identity, the seed): the trial's key names it, and its record depends on nothing else (not on
the engine, the worker, or the order trials run in). The runner schedules the trials not yet
done on an engine (`graspio.tools.runner_engines`: a local process pool, or Ray) and streams
each record to the journal, ``trials.jsonl`` (`graspio.tools.runner_journal`), as it finishes,
durably. So a run stopped by Ctrl-C, SIGTERM or a kill resumes (``resume=True``) from what the
journal holds: no finished trial is run again, none is lost, and the records and the summary
built from them are those of a run never stopped.
"""

from __future__ import annotations

import contextlib
import sys
import uuid
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Generic, TypeVar

from graspio.tools import runner_journal
from graspio.tools.runner_engines import Engine, TrialFn
from tqdm import tqdm

tqdm.monitor_interval = 0  # no monitor thread: the bar moves on every finished trial

T = TypeVar("T")


@dataclass(frozen=True)
class Experiment(Generic[T]):
    """What the runner needs of an experiment: its name, parameters and seed (the journal's
    header: a resume with other ones is refused), its trials, each trial's key, and the trial
    function (module-level, importable by name; it returns a JSON-ready record)."""

    name: str
    params: Mapping[str, Any]
    seed: int
    trials: Sequence[T]
    key: Callable[[T], str]
    run: TrialFn
    unit: str = "trial"
    """What the progress bar counts ("grasp")."""

    def header(self) -> dict[str, Any]:
        return runner_journal.header(self.name, self.params, self.seed, len(self.trials))


@dataclass
class Outcome:
    """The records of every trial, by key in the experiment's order; how many came from the
    journal of an earlier run; this run's id."""

    records: dict[str, dict[str, Any]]
    resumed: int
    run_id: str
    runs: dict[str, dict[str, Any]] = field(default_factory=dict)


class Interrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM during `run`: the workers are gone, every finished record is in the
    journal; ``outcome`` holds those records (a resume runs only the rest)."""

    def __init__(self, outcome: Outcome) -> None:
        super().__init__(f"interrupted after {len(outcome.records)} trial(s)")
        self.outcome = outcome


def check_resume(experiment: Experiment[Any], journal: Path) -> runner_journal.Resumed | None:
    """What a resume would start from: None when there is no journal yet (the run starts
    afresh); raises `runner_journal.JournalError` for a journal of another experiment, other
    parameters or seed, before any work."""
    if not journal.exists():
        return None
    return runner_journal.read(journal, experiment.header())


def run(
    experiment: Experiment[Any],
    engine: Engine,
    *,
    journal: Path | None,
    resume: bool = False,
    progress: bool = True,
) -> Outcome:
    """Run the trials of ``experiment`` that ``journal`` does not hold yet (all of them unless
    ``resume``; without a journal nothing is kept on disk) on ``engine``; each record goes to
    the journal the moment it comes back. KeyboardInterrupt ends the engine's workers and
    raises `Interrupted`."""
    keyed = [(experiment.key(trial), trial) for trial in experiment.trials]
    keys = [key for key, _ in keyed]
    if len(set(keys)) != len(keys):
        raise ValueError(f"{experiment.name}: two trials share a key")
    found = check_resume(experiment, journal) if (resume and journal is not None) else None
    done: dict[str, dict[str, Any]] = {}
    runs: dict[str, dict[str, Any]] = {}
    if found is not None:
        wanted = set(keys)
        done = {k: r for k, r in found.records.items() if k in wanted}
        runs = {k: found.runs[k] for k in done}
    run_id = uuid.uuid4().hex
    todo = [(key, trial) for key, trial in keyed if key not in done]
    outcome = Outcome(done, len(done), run_id, runs)
    bar = tqdm(
        total=len(keyed),
        initial=len(done),
        desc=f"{experiment.unit}s",
        unit=experiment.unit,
        file=sys.stderr,
        disable=not progress,
        dynamic_ncols=True,
    )
    with contextlib.ExitStack() as stack:
        stack.callback(bar.close)
        log = None
        if journal is not None:
            log = runner_journal.Journal(journal, experiment.header(), found)
            stack.callback(log.close)
        if not todo:
            return _ordered(outcome, keys)
        results = stack.enter_context(contextlib.closing(engine.results(experiment.run, todo)))
        try:
            for key, record, worker in results:
                made = {"id": run_id, "engine": engine.name, **worker}
                if log is not None:
                    log.append(key, record, made)
                outcome.records[key] = record
                outcome.runs[key] = made
                bar.update(1)
        except KeyboardInterrupt:
            raise Interrupted(_ordered(outcome, keys)) from None
    return _ordered(outcome, keys)


def _ordered(outcome: Outcome, keys: Sequence[str]) -> Outcome:
    outcome.records = {k: outcome.records[k] for k in keys if k in outcome.records}
    return outcome
