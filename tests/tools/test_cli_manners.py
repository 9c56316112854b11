"""The `graspio` command's manners (issue 10): --version, a --help that loads nothing heavy,
graspio's log levels without third-party debug output, a quiet end on a closed pipe, and bench
targets judged in the JSON and the exit status."""

from __future__ import annotations

import importlib.metadata
import json
import logging
import os
import subprocess
import sys
from collections.abc import Iterator

import pytest
from graspio.tools import bench, cli

GRASPIO = [sys.executable, "-m", "graspio.tools"]
HEAVY = ("pybullet", "matplotlib", "scipy", "can", "pymodbus", "tqdm", "graspio.emulators.world")


@pytest.fixture(autouse=True)
def _restore_logging() -> Iterator[None]:
    root, ours = logging.getLogger(), logging.getLogger("graspio")
    saved = (root.level, list(root.handlers), ours.level, list(ours.handlers), ours.propagate)
    yield
    root.setLevel(saved[0])
    root.handlers[:] = saved[1]
    ours.setLevel(saved[2])
    ours.handlers[:] = saved[3]
    ours.propagate = saved[4]


def test_version_is_the_installed_package_version(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as stop:
        cli.main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.strip() == f"graspio {importlib.metadata.version('graspio')}"


_PROBE = """
import sys
from graspio.tools import cli
try:
    cli.main(sys.argv[1:])
except SystemExit as stop:
    code = stop.code
heavy = {heavy!r}
print(code, sorted(m for m in sys.modules if m in heavy or m.startswith(heavy)))
"""


@pytest.mark.slow
@pytest.mark.parametrize(
    "argv",
    [
        ["--help"],
        ["--version"],
        ["emulate", "--help"],
        ["emulate", "robotiq", "--object-mm", "-5"],
        ["experiment", "reactive-regrasp", "--help"],
        ["experiment", "reactive-regrasp", "--trials", "0"],
        ["bench", "world", "--steps", "0"],
        ["bench", "--help"],
        ["nope"],
    ],
)
def test_help_and_usage_errors_import_nothing_heavy(argv: list[str]) -> None:
    done = subprocess.run(
        [sys.executable, "-c", _PROBE.format(heavy=HEAVY), *argv],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    code, loaded = done.stdout.strip().splitlines()[-1].split(" ", 1)
    assert code in ("0", "2")
    assert loaded == "[]", f"{argv} imported {loaded}"
    assert "pybullet build time" not in done.stderr


@pytest.mark.parametrize(
    ("argv", "level"),
    [([], logging.INFO), (["-v"], logging.DEBUG), (["-q"], logging.WARNING)]
    + [(["--log-level", name], getattr(logging, name.upper())) for name in ("error", "DEBUG")],
)
def test_log_flags_set_graspios_level_and_leave_third_parties_at_warning(
    argv: list[str], level: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    from graspio.tools import experiment  # noqa: PLC0415

    seen: dict[str, int] = {}

    def run(args: object) -> int:
        for name in ("graspio", "graspio.emulate.wire", "graspio.emulators.hosts.pty_host"):
            seen[name] = logging.getLogger(name).getEffectiveLevel()
        for name in ("can", "can.interfaces.slcan", "matplotlib", "pymodbus", "urllib3"):
            seen[name] = logging.getLogger(name).getEffectiveLevel()
        return 0

    monkeypatch.setattr(experiment, "run_reactive_regrasp", run)
    monkeypatch.setattr(experiment, "check_reactive_regrasp", lambda args: None)
    assert cli.main([*argv, "experiment", "reactive-regrasp"]) == 0
    assert seen["graspio"] == seen["graspio.emulate.wire"] == level
    assert seen["graspio.emulators.hosts.pty_host"] == level
    for name in ("can", "can.interfaces.slcan", "matplotlib", "pymodbus", "urllib3"):
        assert seen[name] == logging.WARNING, name


def test_a_closed_stdout_ends_quietly(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from graspio.tools import bench_robotiq  # noqa: PLC0415

    monkeypatch.setattr(bench_robotiq, "measure", lambda args: {"polls_per_s": 1.0, "x": "y" * 99})
    read, write = os.pipe()
    os.close(read)  # the reader is gone before the first byte (`| head -c 0`)
    with open(write, "w", encoding="utf-8") as closed:
        monkeypatch.setattr(sys, "stdout", closed)
        assert cli.main(["bench", "robotiq", "--json"]) == cli.EXIT_BROKEN_PIPE
        # stdout now goes to /dev/null, so the interpreter's last flush cannot fail
        assert os.readlink(f"/proc/self/fd/{write}") == os.devnull
        closed.write("more")
    assert capsys.readouterr().err == ""


def test_targets_are_judged_in_the_result() -> None:
    result = {
        "rate": 90.0,
        "lost": 0,
        "late": 2,
        "targets": {"rate": {"at_least": 100}, "lost": {"at_most": 0}, "late": {"at_most": 1}},
    }
    assert not bench.judge_targets(result)
    assert result["targets"] == {
        "rate": {"target": 100, "kind": "at_least", "measured": 90.0, "met": False},
        "lost": {"target": 0, "kind": "at_most", "measured": 0, "met": True},
        "late": {"target": 1, "kind": "at_most", "measured": 2, "met": False},
    }
    assert bench.judge_targets({"rate": 120.0, "targets": {"rate": {"at_least": 100}}})
    assert bench.judge_targets({"rate": 1.0})  # no stated target: nothing to miss


@pytest.mark.parametrize(("rate", "code"), [(50.0, bench.EXIT_TARGET_MISSED), (500.0, 0)])
def test_a_missed_target_shows_in_the_json_and_the_exit_status(
    rate: float, code: int, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from graspio.tools import bench_robotiq  # noqa: PLC0415

    monkeypatch.setattr(
        bench_robotiq,
        "measure",
        lambda args: {"polls_per_s": rate, "targets": {"polls_per_s": {"at_least": 100}}},
    )
    assert cli.main(["bench", "robotiq", "--json"]) == code
    out, err = capsys.readouterr()
    target = json.loads(out)["targets"]["polls_per_s"]
    assert target == {"target": 100, "kind": "at_least", "measured": rate, "met": code == 0}
    assert ("missed target(s): polls_per_s" in err) == (code != 0)
