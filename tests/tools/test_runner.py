"""The experiment runner (issue 12): the same seed gives the same records on every engine and
worker count; a run stopped part way resumes without redoing a finished trial or losing one; a
journal cut mid-line, or made with other parameters, is handled as it must be; the ray engine
without Ray is a usage error.

The journal tests run a small pure experiment of this module in process; the engine and command
tests run real paper 003 re-grasp trials, the smallest set that still has both arms. One Ray
session (2 CPUs, as on CI) is shared by the module's Ray tests: starting Ray costs seconds.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from graspio.tools import cli, runner
from graspio.tools.regrasp_experiment import experiment, trial_specs
from graspio.tools.runner_engines import Engine, LocalEngine, RayEngine
from graspio.tools.runner_journal import JournalError, load_records

GRASPIO = [sys.executable, "-m", "graspio.tools"]
SMALL = ["--trials", "1", "--objects", "o0", "--configs", "z 10 %", "y 10 %"]
"""4 grasps: two configurations, both arms."""


def square(n: int) -> dict[str, Any]:
    """A pure trial: its record depends only on the trial (and the seed folded into it)."""
    digest = hashlib.sha256(str(n).encode()).hexdigest()[:8]
    return {"n": n, "square": n * n, "digest": digest}


def pure(trials: int = 5, seed: int = 0, **params: Any) -> runner.Experiment[int]:
    return runner.Experiment(
        name="squares",
        params={"count": trials, **params},
        seed=seed,
        trials=[seed * 1000 + i for i in range(trials)],
        key=lambda n: f"n{n:04d}",
        run=square,
    )


class Stop(LocalEngine):
    """A local engine that is interrupted (as by Ctrl-C) after ``after`` records."""

    def __init__(self, after: int) -> None:
        super().__init__(1)
        self.after = after

    def results(self, fn: Any, items: Any) -> Iterator[Any]:  # type: ignore[override]
        for i, done in enumerate(super().results(fn, items)):
            if i == self.after:
                raise KeyboardInterrupt
            yield done


def test_records_stream_to_the_journal_under_a_header(tmp_path: Path) -> None:
    journal = tmp_path / "trials.jsonl"
    outcome = runner.run(pure(), LocalEngine(1), journal=journal, progress=False)
    lines = [json.loads(line) for line in journal.read_text().splitlines()]
    assert lines[0]["header"]["experiment"] == "squares"
    assert lines[0]["header"]["params"] == {"count": 5} and lines[0]["header"]["seed"] == 0
    assert [row["record"] for row in lines[1:]] == [square(i) for i in range(5)]
    assert {row["run"]["id"] for row in lines[1:]} == {outcome.run_id}
    assert list(outcome.records) == [f"n{i:04d}" for i in range(5)]


def test_an_interrupted_run_resumes_without_redoing_a_trial(tmp_path: Path) -> None:
    journal = tmp_path / "trials.jsonl"
    with pytest.raises(runner.Interrupted) as stop:
        runner.run(pure(), Stop(after=2), journal=journal, progress=False)
    assert len(stop.value.outcome.records) == 2
    first = {row["trial"]: row["run"]["id"] for row in load_records(journal)}
    assert len(first) == 2
    resumed = runner.run(pure(), LocalEngine(1), journal=journal, resume=True, progress=False)
    assert resumed.resumed == 2
    rows = load_records(journal)
    assert len(rows) == 5 == len({row["trial"] for row in rows})  # nothing run twice
    for row in rows:  # the first run's records kept as they were; only the rest run anew
        expected = first.get(row["trial"], resumed.run_id)
        assert row["run"]["id"] == expected
    fresh = runner.run(pure(), LocalEngine(1), journal=tmp_path / "fresh.jsonl", progress=False)
    assert resumed.records == fresh.records


def test_a_cut_last_line_is_dropped_and_its_trial_redone(tmp_path: Path) -> None:
    journal = tmp_path / "trials.jsonl"
    runner.run(pure(), LocalEngine(1), journal=journal, progress=False)
    whole = journal.read_bytes()
    cut = whole[: whole.rstrip(b"\n").rfind(b"\n") + 1] + whole.splitlines()[-1][:17]
    journal.write_bytes(cut)  # what a kill in mid-write leaves
    outcome = runner.run(pure(), LocalEngine(1), journal=journal, resume=True, progress=False)
    assert outcome.resumed == 4
    rows = load_records(journal)
    assert [row["record"] for row in rows] == [square(i) for i in range(5)]
    assert rows[-1]["run"]["id"] == outcome.run_id
    assert journal.read_bytes().count(b"\n") == 6  # header + 5, the cut piece gone


def test_damage_before_the_last_line_is_refused(tmp_path: Path) -> None:
    journal = tmp_path / "trials.jsonl"
    runner.run(pure(), LocalEngine(1), journal=journal, progress=False)
    lines = journal.read_text().splitlines(keepends=True)
    lines[2] = "garbage\n"
    journal.write_text("".join(lines))
    with pytest.raises(JournalError, match="line 3"):
        runner.run(pure(), LocalEngine(1), journal=journal, resume=True, progress=False)


@pytest.mark.parametrize(
    "other", [pure(seed=1), pure(trials=6), pure(extra="x"), pure(trials=5, seed=0, count=9)]
)
def test_a_resume_with_other_settings_is_refused(
    tmp_path: Path, other: runner.Experiment[int]
) -> None:
    journal = tmp_path / "trials.jsonl"
    runner.run(pure(), LocalEngine(1), journal=journal, progress=False)
    before = journal.read_bytes()
    with pytest.raises(JournalError, match="other settings"):
        runner.run(other, LocalEngine(1), journal=journal, resume=True, progress=False)
    assert journal.read_bytes() == before


def test_the_command_refuses_a_resume_with_another_seed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    planned = experiment(trial_specs(0, 1, objects=["o0"], configs=["z 10 %"]), seed=0, trials=1)
    journal = tmp_path / "trials.jsonl"
    journal.write_text(json.dumps({"header": planned.header()}) + "\n")
    argv = ["experiment", "reactive-regrasp", "--trials", "1", "--objects", "o0"]
    argv += ["--configs", "z 10 %", "--report", str(tmp_path), "--resume"]
    with pytest.raises(SystemExit) as refused:
        cli.main([*argv, "--seed", "3"])
    assert refused.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert "cannot resume" in err and "seed: journal 0, now 3" in err


@pytest.mark.slow
def test_ray_missing_is_a_usage_error(tmp_path: Path) -> None:
    code = (
        "import sys; sys.modules['ray'] = None\n"
        "from graspio.tools import cli\n"
        f"sys.exit(cli.main(['experiment', 'reactive-regrasp', '--engine', 'ray', "
        f"'--trials', '1', '--report', {str(tmp_path)!r}]))"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=False
    )
    assert result.returncode == 2
    last = result.stderr.strip().splitlines()[-1]
    assert 'pip install "graspio[ray]"' in last
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "trials.jsonl").exists()


@pytest.fixture(scope="module")
def ray_session() -> Iterator[Any]:
    """One local Ray with 2 CPUs (CI's) for the module's in-process Ray tests; the engine joins
    it and leaves it up. Made before the leak check's snapshot: Ray's own threads and fds
    (gRPC, its event loops) are the session's, not a test's."""
    import ray  # noqa: PLC0415

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    # Ray workers cannot import a test module by name: send this one's functions by value.
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # type: ignore[no-untyped-call]
    # Warm up: Ray connects to its workers when it first sends them tasks, and keeps those
    # sockets for the session; made here, they are the session's, not a test's.
    ray.get([ray.remote(square).remote(n) for n in range(8)])
    yield ray
    ray.shutdown()


@pytest.mark.slow
def test_a_pure_experiment_gives_the_same_journal_on_every_engine(
    tmp_path: Path, ray_session: Any
) -> None:
    engines: dict[str, Engine] = {"one": LocalEngine(1), "two": LocalEngine(2), "ray": RayEngine(2)}
    rows = {}
    for name, engine in engines.items():
        runner.run(pure(7), engine, journal=tmp_path / f"{name}.jsonl", progress=False)
        rows[name] = _sorted_rows(tmp_path / f"{name}.jsonl")
        assert len(rows[name]) == 7
    assert rows["one"] == rows["two"] == rows["ray"]
    pids = {row["run"]["pid"] for row in load_records(tmp_path / "ray.jsonl")}
    assert os.getpid() not in pids  # run in Ray's workers
    assert ray_session.is_initialized()  # a session the engine joined is left up


@pytest.fixture(scope="module")
def small() -> runner.Experiment[Any]:
    specs = trial_specs(5, 1, objects=["o0"], configs=["z 10 %", "y 10 %"])
    return experiment(specs, seed=5, trials=1)


@pytest.fixture(scope="module")
def local_one(small: runner.Experiment[Any]) -> runner.Outcome:
    return runner.run(small, LocalEngine(1), journal=None, progress=False)


def _sorted_rows(journal: Path) -> list[tuple[str, dict[str, Any]]]:
    return sorted((row["trial"], row["record"]) for row in load_records(journal))


@pytest.mark.slow
def test_one_and_two_local_workers_and_ray_give_the_same_records(
    tmp_path: Path, small: runner.Experiment[Any], local_one: runner.Outcome, ray_session: Any
) -> None:
    two = runner.run(small, LocalEngine(2), journal=tmp_path / "two.jsonl", progress=False)
    assert two.records == local_one.records
    assert len(two.records) == 4
    assert {run["pid"] for run in two.runs.values()} != {os.getpid()}  # in the pool's workers
    engine = RayEngine(2)
    on_ray = runner.run(small, engine, journal=tmp_path / "ray.jsonl", progress=False)
    assert on_ray.records == local_one.records
    assert _sorted_rows(tmp_path / "ray.jsonl") == _sorted_rows(tmp_path / "two.jsonl")
    assert engine.startup_s == 0.0 and engine.shutdown_s is None  # joined, not started


def _descendants(pid: int) -> set[int]:
    """Every process below ``pid``, by /proc (the pool's workers, or Ray's raylet and workers)."""
    found: set[int] = set()
    todo = [pid]
    while todo:
        parent = todo.pop()
        try:
            tasks = os.listdir(f"/proc/{parent}/task")
        except OSError:
            continue
        for task in tasks:
            try:
                with open(f"/proc/{parent}/task/{task}/children") as f:
                    kids = {int(k) for k in f.read().split()}
            except OSError:
                continue
            todo.extend(kids - found)
            found |= kids
    return found


def _wait_gone(pids: set[int], bound_s: float) -> set[int]:
    end = time.monotonic() + bound_s
    while time.monotonic() < end and any(os.path.exists(f"/proc/{p}") for p in pids):
        time.sleep(0.05)
    return {p for p in pids if os.path.exists(f"/proc/{p}")}


def _start(report: Path, *extra: str) -> subprocess.Popen[str]:
    argv = [*GRASPIO, "-q", "experiment", "reactive-regrasp", *SMALL, "--seed", "5"]
    return subprocess.Popen(
        [*argv, "--report", str(report), *extra],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


@pytest.mark.slow
@pytest.mark.parametrize("engine", [["--workers", "2"], ["--engine", "ray", "--workers", "2"]])
def test_a_run_interrupted_from_outside_resumes_to_the_same_records(
    tmp_path: Path, engine: list[str], local_one: runner.Outcome
) -> None:
    report = tmp_path / "report"
    process = _start(report, *engine)
    journal = report / "trials.jsonl"
    deadline = time.monotonic() + 600
    while len(load_records(journal) if journal.exists() else []) < 1:
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "no trial finished in 600 s"
        time.sleep(0.1)
    below = _descendants(process.pid)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert _wait_gone(below, 10.0) == set(), "workers or Ray processes left behind"
    assert "Traceback" not in err
    assert json.loads(out)["interrupted"] is True
    first = {row["trial"]: row["run"]["id"] for row in load_records(journal)}
    assert len(first) >= 1
    again = _start(report, *engine, "--resume")
    out, err = again.communicate(timeout=600)
    assert again.returncode == 0, err
    rows = load_records(journal)
    assert len(rows) == 4 == len({row["trial"] for row in rows})  # no trial run twice
    for row in rows:
        if row["trial"] in first:
            assert row["run"]["id"] == first[row["trial"]]  # kept, not redone
    assert dict(sorted((r["trial"], r["record"]) for r in rows)) == dict(
        sorted(local_one.records.items())
    )
    summary = json.loads(out)
    assert "interrupted" not in summary and summary["seed"] == 5 and summary["trials"] == 2
