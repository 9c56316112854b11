"""Paper 003's controller on the lock-step world, through the real drivers on in-process ports.

One grasp that only the correction saves (the box barely between the fingertips), and the
experiment's determinism: the same seed gives the same records whatever the number of workers.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from graspio.emulators.world.scene import load_scene
from graspio.tools.regrasp_experiment import run_grasp, run_trials, trial_specs
from graspio.tools.regrasp_trials import TABLE_II_COUNTS, TrialSpec, run_trial


@pytest.fixture(scope="module")
def scene():  # type: ignore[no-untyped-def]
    return load_scene("paper003")


def test_the_box_between_the_fingertips_is_lifted_only_with_the_correction(scene) -> None:  # type: ignore[no-untyped-def]
    reactive = run_trial(scene, TrialSpec("o0", "z 10 %", 0, True, 0), run_grasp)
    baseline = run_trial(scene, TrialSpec("o0", "z 10 %", 0, False, 0), run_grasp)
    assert reactive.report.correction is not None
    # The pads felt the box on their fingertip rows only: the move goes down onto it (pad z
    # toward row 0), by 9 mm for a 10 % cover (half the 9 non-active rows, 2 mm each).
    assert reactive.report.correction.dz_mm == pytest.approx(-9.0, abs=1.0)
    assert abs(reactive.report.correction.dy_mm) <= 1.0
    assert reactive.success and reactive.lift_mm >= 190
    assert not baseline.success
    assert baseline.report.correction is None


def test_table_ii_has_417_grasps_per_arm() -> None:
    assert sum(TABLE_II_COUNTS.values()) == 417
    specs = trial_specs(0, None)
    assert len([s for s in specs if s.reactive]) == 417
    assert len(trial_specs(0, 1)) == 2 * sum(1 for n in TABLE_II_COUNTS.values() if n)
    with pytest.raises(ValueError, match="unknown"):
        trial_specs(0, 1, objects=["o42"])


@pytest.mark.slow
def test_same_seed_same_records_for_one_or_two_workers() -> None:
    specs = trial_specs(7, 1, objects=["o0", "o5"], configs=["y 20 %", "β 20°"])
    one = run_trials(specs, workers=1, progress=False)
    two = run_trials(specs, workers=2, progress=False)
    assert one == two
    assert len(one) == len(specs) == 8


@pytest.mark.slow
def test_experiment_command_writes_the_report(tmp_path: Path) -> None:
    out = tmp_path / "report"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "graspio.tools",
            "experiment",
            "reactive-regrasp",
            "--trials",
            "1",
            "--objects",
            "o0",
            "--configs",
            "z 10 %",
            "y 30 %",
            "--report",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    on_disk = json.loads((out / "summary.json").read_text())
    assert summary == on_disk
    assert summary["trials"] == 2 and summary["seed"] == 0
    for key in ("reactive_success_rate", "non_reactive_success_rate"):
        assert 0.0 <= summary[key] <= 1.0
    text = (out / "README.md").read_text()
    for heading in ("Table II", "Table III", "Table IV"):
        assert heading in text
    assert (out / "tactile-correction.png").stat().st_size > 1000
    assert "grasps" in result.stderr  # the progress bar
