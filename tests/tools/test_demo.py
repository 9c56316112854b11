"""`graspio demo`: one reactive re-grasp in real time through pty devices and the real drivers."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest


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
    assert (out / "tactile-maps.png").stat().st_size > 1000
    assert "tactile-maps.png" in (out / "README.md").read_text()
