"""The report `graspio demo` writes: README.md, summary.json and a PNG of the tactile maps."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np
from graspio.control.regrasp.report import GraspReport
from graspio.emulators.world.faults import WorldFault
from graspio.tools.demo_verdict import Verdict
from graspio.tools.regrasp_experiment import TrialRecord, record_maps
from graspio.tools.regrasp_report import tactile_figure


def write_report(
    out: Path,
    report: GraspReport | None,
    told: Verdict,
    *,
    name: str,
    config: str,
    shifts: tuple[float, float, float],
    lift_mm: float,
    held: bool,
    fault: WorldFault | None,
    lag: dict[str, float | int],
    wall_s: float,
) -> dict[str, Any]:
    """Write the report into ``out`` (each file replaced whole) and return the summary."""
    out.mkdir(parents=True, exist_ok=True)
    c = None if report is None else report.correction
    correction = None if c is None else (c.dy_mm, c.dz_mm, float(np.degrees(c.beta_rad)))
    figure = False
    if report is not None and correction is not None:
        rec = TrialRecord(
            obj=name,
            config=config,
            index=0,
            reactive=True,
            success=told.success,
            lift_mm=round(lift_mm, 2),
            between_pads=held,
            outcome=report.outcome.name,
            shift_y_mm=shifts[0],
            shift_z_mm=shifts[1],
            beta_deg=shifts[2],
            correction=correction,
            contact_maps=record_maps(report.contact_maps),
            final_maps=record_maps(report.final_maps),
            sim_s=wall_s,
        )
        figure = tactile_figure([rec], out / "tactile-maps.png")
    summary: dict[str, Any] = {
        "demo": "reactive-regrasp",
        "object": name,
        "config": config,
        "success": told.success,
        "cause": told.cause,
        "lift_mm": round(lift_mm, 1),
        "between_pads": held,
        "outcome": None if report is None else report.outcome.name,
        "world_fault": None if fault is None else str(fault),
        "correction": correction,
        "stale_frames_refused": 0 if report is None else report.stale_frames_refused,
        "said": list(told.lines),
        **lag,
        "wall_s": round(wall_s, 1),
    }
    _replace(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    lines = [
        "# graspio demo: one reactive tactile re-grasp (paper 003)",
        "",
        f"Object {name}, initial pose error {config} (y {shifts[0]:+.1f} mm, z "
        f"{shifts[1]:+.1f} mm, beta {shifts[2]:+.0f} deg); real time through pty devices and "
        "the real drivers.",
        "",
        f"- result: **{'success' if told.success else 'failure'}** ({told.cause})",
        *(f"- {line}" for line in told.lines),
        f"- correction (dy mm, dz mm, beta deg): {correction}",
        f"- the world was at most {lag['world_max_behind_ms']} ms behind real time "
        f"({lag['world_skipped_steps']} steps skipped)",
        "",
    ]
    if figure:
        lines += ["![tactile maps before and after the correction](tactile-maps.png)", ""]
    _replace(out / "README.md", "\n".join(lines))
    return summary


def _replace(path: Path, text: str) -> None:
    """Write ``path`` whole or not at all (a reader never sees half a file)."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)
