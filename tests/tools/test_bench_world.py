"""`graspio bench world --json --quick`: one JSON object with the documented keys and types.

A smoke test of the benchmark's plumbing (a few steps, one short grasp); it never judges a time.
"""

from __future__ import annotations

import json
import subprocess
import sys

GRASPIO = [sys.executable, "-m", "graspio.tools"]
DEVICES = (
    "robotiq",
    "tactile-pads",
    "barrett",
    "proximity",
    "remodel-tactile",
    "remodel-proximity",
)


def test_bench_world_json_has_its_keys() -> None:
    done = subprocess.run(
        [*GRASPIO, "bench", "world", "--json", "--quick"],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    # --quick is a smoke test: its speed-up may miss the target, which exits 3 (not a failure)
    assert done.returncode in (0, 3), done.stderr
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 1, done.stdout  # progress goes to stderr
    result = json.loads(lines[0])
    assert "lock-step grasp" in done.stderr
    for key in ("steps_per_s", "steps_per_s_bare", "sensing_cost_ratio", "device_rate_hz"):
        assert set(result[key]) == set(DEVICES), key
    skipped = result["skipped"]
    for device in DEVICES:
        rate = result["steps_per_s"][device]
        if device in skipped:
            assert rate is None
            assert isinstance(skipped[device], str)
        else:
            assert isinstance(rate, float) and rate > 0
            assert isinstance(result["steps_per_s_bare"][device], float)
    # The 2F-85 and its pads ship with graspio: never skipped.
    assert "robotiq" not in skipped and "tactile-pads" not in skipped
    for key in ("lockstep_speedup", "lockstep_wall_s", "lockstep_sim_s", "lockstep_lift_mm"):
        assert isinstance(result[key], float) and result[key] > 0, key
    assert result["lockstep_sim_s"] >= result["grasp_s"]
    assert isinstance(result["tactile_frames"], int) and result["tactile_frames"] > 0
