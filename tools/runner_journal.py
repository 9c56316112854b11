"""``trials.jsonl``: the experiment runner's journal, one JSON object a line.

The first line is the header, ``{"header": {...}}``: the format, the experiment's name, its
parameters, its seed and how many trials it plans. Every later line is one finished trial,
``{"trial": KEY, "record": {...}, "run": {...}}``: ``record`` is what the trial returned (a pure
function of the experiment, the trial and the seed, so it is the same for every engine and
worker count), ``run`` how this record was made (the run's id, the worker's pid, its wall-clock
start and duration), which differs from run to run and is never part of the results.

Each line is appended, flushed and fsynced before the next, so a kill loses at most the line
being written. On resume a last line cut short (no newline, or not JSON) is dropped and the file
cut back to the end of the last whole record, and that trial runs again; a broken line anywhere
else is damage the runner did not cause, and it refuses the file rather than guess.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

FORMAT = "graspio-trials/1"


class JournalError(ValueError):
    """A journal that cannot be resumed: another experiment, other parameters or seed, or
    damaged beyond its last line. The message says which and how to start afresh."""


def header(experiment: str, params: Mapping[str, Any], seed: int, planned: int) -> dict[str, Any]:
    """The header line's contents; JSON-normalised, so it compares equal to one read back."""
    made = {
        "format": FORMAT,
        "experiment": experiment,
        "params": dict(params),
        "seed": seed,
        "planned_trials": planned,
    }
    normal: dict[str, Any] = json.loads(json.dumps(made))
    return normal


@dataclass
class Resumed:
    """What a journal already holds: the records by trial key, the run record of each, and
    the byte length of its whole lines (where appending resumes)."""

    records: dict[str, dict[str, Any]] = field(default_factory=dict)
    runs: dict[str, dict[str, Any]] = field(default_factory=dict)
    good_bytes: int = 0
    dropped_tail: bool = False


def _line(obj: Mapping[str, Any]) -> bytes:
    return (json.dumps(obj, ensure_ascii=False, sort_keys=True) + "\n").encode("utf-8")


def read(path: Path, expected: Mapping[str, Any]) -> Resumed:
    """Read ``path`` for a resume of the run described by ``expected`` (a `header`); raise
    `JournalError` when it belongs to another run or is damaged before its last line."""
    data = path.read_bytes()
    lines = data.split(b"\n")
    # After the last newline: empty for a whole file, else a line a kill cut short.
    tail = lines.pop()
    resumed = Resumed(dropped_tail=bool(tail))
    offset = 0
    for number, raw in enumerate(lines, start=1):
        try:
            obj = json.loads(raw)
        except ValueError:
            obj = None
        if not isinstance(obj, dict):
            if number == len(lines) and not tail:
                # A last line with its newline but not JSON: a write cut short and padded by
                # the file system after a crash. Dropped like a line without its newline.
                resumed.dropped_tail = True
                break
            raise JournalError(f"{path}: line {number} is not a trial record; run without --resume")
        if number == 1:
            _check_header(path, obj.get("header"), expected)
        else:
            key = obj.get("trial")
            if not isinstance(key, str) or not isinstance(obj.get("record"), dict):
                raise JournalError(f"{path}: line {number} is not a trial record")
            resumed.records.setdefault(key, obj["record"])
            resumed.runs.setdefault(key, obj.get("run", {}))
        offset += len(raw) + 1
    if offset == 0:
        raise JournalError(f"{path} has no header line; run without --resume to start afresh")
    resumed.good_bytes = offset
    return resumed


def _check_header(path: Path, found: Any, expected: Mapping[str, Any]) -> None:
    if not isinstance(found, dict):
        raise JournalError(f"{path} has no header line; run without --resume to start afresh")
    differ = [k for k in ("format", "experiment", "seed", "params") if found.get(k) != expected[k]]
    if differ:
        detail = "; ".join(f"{k}: journal {found.get(k)!r}, now {expected[k]!r}" for k in differ)
        raise JournalError(
            f"cannot resume {path}: it was run with other settings ({detail}); "
            "run with the same ones, or without --resume to start afresh"
        )


class Journal:
    """The open journal: `append` writes one record line and makes it durable."""

    def __init__(self, path: Path, head: Mapping[str, Any], resumed: Resumed | None) -> None:
        self.path = path
        if resumed is None:
            self._file: IO[bytes] = path.open("wb")
            self._write(_line({"header": dict(head)}))
        else:
            self._file = path.open("r+b")
            self._file.truncate(resumed.good_bytes)  # a half-written last line goes
            self._file.seek(resumed.good_bytes)

    def append(self, key: str, record: Mapping[str, Any], run: Mapping[str, Any]) -> None:
        self._write(_line({"trial": key, "record": dict(record), "run": dict(run)}))

    def _write(self, line: bytes) -> None:
        self._file.write(line)
        self._file.flush()
        os.fsync(self._file.fileno())

    def close(self) -> None:
        self._file.close()


def load_records(path: Path) -> list[dict[str, Any]]:
    """Every trial line of a journal (header skipped, a cut last line ignored), as written."""
    rows: list[dict[str, Any]] = []
    text = path.read_text(encoding="utf-8")
    # [1:-1]: not the header, nor what follows the last newline (nothing, or a cut line).
    for raw in text.split("\n")[1:-1]:
        try:
            obj = json.loads(raw)
        except ValueError:
            continue
        if isinstance(obj, dict) and "trial" in obj:
            rows.append(obj)
    return rows
