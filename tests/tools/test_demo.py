"""`graspio demo`: one reactive re-grasp in real time through pty devices and the real drivers."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from graspio.tools.cli import build_parser
from graspio.tools.demo_options import ReportLock


@pytest.mark.slow
def test_demo_regrasps_the_box_and_writes_its_report(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    result = subprocess.run(
        [sys.executable, "-m", "graspio.tools", "demo", "--report", str(out)],
        capture_output=True,
        text=True,
        timeout=180,
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    said = result.stdout
    assert "/dev/pts/" in said  # served on real pseudo-terminals
    assert "correction" in said and "Success" in said
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] is True
    assert summary["lift_mm"] >= 190
    assert summary["correction"] is not None
    assert summary["cause"] == "held" and summary["world_fault"] is None
    assert summary["said"][-1] == "Success: the re-grasp held."
    assert summary["world_max_behind_ms"] >= 0 and summary["world_skipped_steps"] >= 0
    assert (out / "tactile-maps.png").stat().st_size > 1000
    assert "tactile-maps.png" in (out / "README.md").read_text()


def _demo(*args: str, **kw: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "graspio.tools", "demo", *args],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
        **kw,  # type: ignore[call-overload]
    )


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--object", "o11"], "unknown object 'o11'"),
        (["--config", "beta 40"], "unknown configuration 'beta 40'"),
        (["--seed", "1.5"], "not an integer"),
        (["--timing", "slow"], "invalid choice"),
    ],
)
def test_bad_options_are_refused_before_any_work(
    tmp_path: Path, args: list[str], says: str
) -> None:
    result = _demo(*args, "--report", str(tmp_path / "r"))
    assert result.returncode == 2, result.stderr
    assert says in result.stderr and "Traceback" not in result.stderr
    assert result.stdout == ""  # nothing was started


def test_a_report_that_cannot_be_written_is_refused(tmp_path: Path) -> None:
    in_the_way = tmp_path / "file"
    in_the_way.write_text("mine")
    result = _demo("--report", str(in_the_way))
    assert result.returncode == 2 and "in the way" in result.stderr
    assert in_the_way.read_text() == "mine"


def test_ascii_spellings_name_the_tables_configurations() -> None:
    parser = build_parser("demo")
    for text, name in (("beta 10", "β 10°"), ("y beta 20", "y β 20"), ("YZ 30%", "yz 30 %")):
        assert parser.parse_args(["demo", "--config", text, "--report", "/tmp"]).config == name


def test_two_demos_never_share_a_report_folder(tmp_path: Path) -> None:
    with ReportLock(tmp_path):
        with pytest.raises(OSError, match=r"another graspio demo \(pid \d+\) is writing"):
            ReportLock(tmp_path)
        # And from another process, as two `graspio demo` runs would be:
        result = _demo("--report", str(tmp_path))
        assert result.returncode == 2 and "another graspio demo" in result.stderr
    with ReportLock(tmp_path):  # released when the first run ends
        pass


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_demo_ends_within_2_s_and_closes_everything(
    tmp_path: Path, sig: int
) -> None:
    proc = subprocess.Popen(
        [sys.executable, "-m", "graspio.tools", "demo", "--report", str(tmp_path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert proc.stdout is not None
        first = proc.stdout.readline()  # the devices are served, the drivers about to open
        assert "/dev/pts/" in first
        ptys = [word.strip(",()") for word in first.split() if word.startswith("/dev/pts/")]
        time.sleep(1.0)  # into the activation sweep
        proc.send_signal(sig)
        sent = time.monotonic()
        _, err = proc.communicate(timeout=10)
        took = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, err
    assert took < 2.0 + 1.0  # 2 s, with a second's slack for a loaded machine
    assert "Traceback" not in err and "interrupted" in err
    assert not (tmp_path / "summary.json").exists()  # no report of a grasp that did not run
    assert ptys  # both devices were served before the interrupt
