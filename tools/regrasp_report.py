"""The report of paper 003's experiment: its Tables II-IV in Markdown, a figure of tactile maps
before and after a correction (PNG), ``summary.json`` and every trial in ``trials.json``."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")  # files only: no display, no GUI toolkit
import matplotlib.pyplot as plt
import numpy as np
from graspio.tools.regrasp_experiment import ACTIVE_RTOL, TrialRecord, slim
from graspio.tools.regrasp_trials import CONFIGS, OBJECTS

FIGURE = "tactile-correction.png"


def _cell(records: Sequence[TrialRecord], obj: str, config: str, reactive: bool) -> str:
    mine = [r for r in records if r.obj == obj and r.config == config and r.reactive == reactive]
    if not mine:
        return "n/a"
    return f"{sum(r.success for r in mine)}/{len(mine)}"


def object_table(records: Sequence[TrialRecord], reactive: bool) -> str:
    head = "| | " + " | ".join(OBJECTS) + " |\n|---|" + "---|" * len(OBJECTS) + "\n"
    rows = [
        f"| {c.name} | " + " | ".join(_cell(records, o, c.name, reactive) for o in OBJECTS) + " |"
        for c in CONFIGS
    ]
    return head + "\n".join(rows) + "\n"


def _rate(records: Sequence[TrialRecord]) -> str:
    if not records:
        return "n/a"
    ok = sum(r.success for r in records)
    return f"{ok}/{len(records)} ({100 * ok / len(records):.0f} %)"


def summary_table(records: Sequence[TrialRecord]) -> str:
    lines = ["| | non-reactive grasping | with reactive grasping |", "|---|---|---|"]
    for c in CONFIGS:
        arms = [[r for r in records if r.config == c.name and r.reactive == x] for x in (0, 1)]
        lines.append(f"| {c.name} | {_rate(arms[0])} | {_rate(arms[1])} |")
    total = [[r for r in records if r.reactive == x] for x in (False, True)]
    lines.append(f"| **Total** | **{_rate(total[0])}** | **{_rate(total[1])}** |")
    return "\n".join(lines) + "\n"


def summary(
    records: Sequence[TrialRecord], *, seed: int, trials: int | None, wall_s: float
) -> dict[str, Any]:
    reactive = [r for r in records if r.reactive]
    baseline = [r for r in records if not r.reactive]
    corrected = [r for r in reactive if r.correction is not None]

    def rate(rs: Sequence[TrialRecord]) -> float:
        return round(sum(r.success for r in rs) / len(rs), 4) if rs else 0.0

    return {
        "experiment": "reactive-regrasp",
        "paper": "003_13855e38aa0055aa.txt",
        "scene": "paper003",
        "seed": seed,
        "trials": len(reactive),
        "trials_per_cell": "table-ii" if trials is None else trials,
        "reactive_success_rate": rate(reactive),
        "non_reactive_success_rate": rate(baseline),
        "reactive_successes": sum(r.success for r in reactive),
        "non_reactive_successes": sum(r.success for r in baseline),
        "reactive_corrections": len(corrected),
        "active_rtol": ACTIVE_RTOL,
        "per_configuration": {
            c.name: {
                "reactive": rate([r for r in reactive if r.config == c.name]),
                "non_reactive": rate([r for r in baseline if r.config == c.name]),
            }
            for c in CONFIGS
            if any(r.config == c.name for r in records)
        },
        "simulated_s": round(sum(r.sim_s for r in records), 1),
        "wall_s": round(wall_s, 1),
    }


def _examples(records: Sequence[TrialRecord]) -> list[TrialRecord]:
    """Up to three corrected, successful reactive grasps: one z, one y, one beta (paper Fig. 7)."""
    picks: list[TrialRecord] = []
    for prefix in ("z ", "y ", "β "):
        for r in records:
            if (
                r.reactive
                and r.success
                and r.correction is not None
                and r.contact_maps
                and r.final_maps
                and r.config.startswith(prefix)
            ):
                picks.append(r)
                break
    return picks


def tactile_figure(examples: Sequence[TrialRecord], path: Path) -> bool:
    if not examples:
        return False
    fig, axes = plt.subplots(len(examples), 4, figsize=(10, 2.7 * len(examples)), squeeze=False)
    for row, rec in zip(axes, examples, strict=True):
        assert rec.contact_maps is not None and rec.final_maps is not None
        maps = [*rec.contact_maps, *rec.final_maps]
        top = max(float(np.max(m)) for m in maps) or 1.0
        titles = [
            "left, first contact",
            "right, first contact",
            "left, re-grasped",
            "right, re-grasped",
        ]
        for ax, m, title in zip(row, maps, titles, strict=True):
            ax.imshow(np.asarray(m), cmap="viridis", vmin=0, vmax=top, origin="upper")
            ax.set_title(title, fontsize=8)
            ax.set_xticks([0, 5, 10])
            ax.set_yticks([0, 5, 10])
        assert rec.correction is not None
        dy, dz, beta = rec.correction
        row[0].set_ylabel(
            f"{rec.obj} {rec.config}\ndy {dy:+.1f} mm dz {dz:+.1f} mm\nβ {beta:+.1f}°", fontsize=8
        )
    fig.suptitle(
        "Tactile maps (counts over the offset; row 0 at the fingertip) before and after "
        "the correction",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def _write_trials(records: Sequence[TrialRecord], out: Path) -> None:
    rows = [slim(r) for r in records]
    (out / "trials.json").write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")


def write_partial(
    records: Sequence[TrialRecord],
    out: Path,
    *,
    seed: int,
    trials: int | None,
    planned: int,
    wall_s: float,
) -> dict[str, Any]:
    """An interrupted run: the finished trials in trials.json and their summary.json, marked
    ``"interrupted": true`` with how many of how many were run; no tables or figure (their
    rates would read as the experiment's)."""
    out.mkdir(parents=True, exist_ok=True)
    data = summary(records, seed=seed, trials=trials, wall_s=wall_s)
    data.update({"interrupted": True, "finished_trials": len(records), "planned_trials": planned})
    (out / "summary.json").write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    _write_trials(records, out)
    return data


def write_report(
    records: Sequence[TrialRecord], out: Path, *, seed: int, trials: int | None, wall_s: float
) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    data = summary(records, seed=seed, trials=trials, wall_s=wall_s)
    (out / "summary.json").write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    _write_trials(records, out)
    has_figure = tactile_figure(_examples(records), out / FIGURE)
    counts = "Table II's trial counts" if trials is None else f"{trials} per cell"
    text = [
        "# Reactive tactile re-grasp (paper 003), reproduced in the graspio world",
        "",
        f"Seed {seed}; {data['trials']} grasps per arm ({counts}, n/a cells skipped); "
        f"scene `paper003`; lock-step, {data['simulated_s']} s simulated in {data['wall_s']} s.",
        "",
        f"- reactive success: **{data['reactive_success_rate']:.1%}** "
        f"({data['reactive_successes']}/{data['trials']}), one correction move at most",
        f"- non-reactive success: **{data['non_reactive_success_rate']:.1%}** "
        f"({data['non_reactive_successes']}/{data['trials']})",
        "- the paper: 91 % and 31 % (Table IV)",
        "",
        "Success is judged on world truth: after a 200 mm lift and a 2 s hold the object is at "
        "least 190 mm above where it started and still touches both pads.",
        "",
        "## Table II: with reactive grasping",
        "",
        object_table(records, True),
        "## Table III: without reactive grasping",
        "",
        object_table(records, False),
        "## Table IV: summary",
        "",
        summary_table(records),
    ]
    if has_figure:
        text += ["## Tactile maps before and after a correction", "", f"![maps]({FIGURE})", ""]
    text += [
        "## Reading the numbers",
        "",
        f"Rows (columns) are active at >= {1 - ACTIVE_RTOL:.2f} x the mean of the row (column) "
        "averages; the shift is (non-active cells low side - high side) / 2 x 2 mm; beta = "
        "arctan(l / d). The objects, their sizes and masses, and the pads' grip model are the "
        "world's (emulators/world/scenes/paper003.toml, robotiq_2f85_plants.py), not measured "
        "on the paper's hardware.",
        "",
    ]
    (out / "README.md").write_text("\n".join(text), encoding="utf-8")
    return data
