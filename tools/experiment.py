"""``graspio experiment NAME``: the papers' experiments on the built-in emulated world.

``graspio experiment reactive-regrasp [--trials N] [--seed S] [--workers W] [--report DIR]``
runs paper 003's Tables II-IV (003_13855e38aa0055aa.txt) in lock-step: by default Table II's
trials (417 grasps per arm), ``--trials N`` for N per cell instead; both arms, W worker
processes, a progress bar on standard error, the report (Markdown, PNG, summary.json) in DIR.
The summary goes to standard output as one line of JSON.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from graspio.tools.regrasp_experiment import run_trials, trial_specs
from graspio.tools.regrasp_report import write_report

DEFAULT_REPORT = Path("graspio-reports") / "reactive-regrasp"


def _positive(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} is not a positive count")
    return value


def add_parser(commands: Any) -> None:
    parser = commands.add_parser("experiment", help="run a paper's experiment in lock-step")
    names = parser.add_subparsers(dest="experiment", required=True, metavar="NAME")
    regrasp = names.add_parser(
        "reactive-regrasp",
        help="paper 003: reactive tactile re-grasp vs direct grasps (Tables II-IV)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    regrasp.add_argument(
        "--trials",
        type=_positive,
        default=None,
        metavar="N",
        help="grasps per object and configuration (default: Table II's)",
    )
    regrasp.add_argument("--seed", type=int, default=0, metavar="S", help="run seed (default 0)")
    regrasp.add_argument(
        "--workers", type=_positive, default=1, metavar="W", help="worker processes (default 1)"
    )
    regrasp.add_argument(
        "--report",
        type=Path,
        default=DEFAULT_REPORT,
        metavar="DIR",
        help=f"report folder (default {DEFAULT_REPORT})",
    )
    regrasp.add_argument(
        "--objects", nargs="+", default=None, metavar="OBJ", help="only these objects (o0..o9)"
    )
    regrasp.add_argument(
        "--configs",
        nargs="+",
        default=None,
        metavar="CONFIG",
        help="only these configurations (e.g. 'y 30 %%' 'β 20°')",
    )
    regrasp.set_defaults(run=run_reactive_regrasp)


def run_reactive_regrasp(args: argparse.Namespace) -> int:
    try:
        specs = trial_specs(args.seed, args.trials, objects=args.objects, configs=args.configs)
    except ValueError as err:
        print(f"graspio experiment: {err}", file=sys.stderr)
        return 2
    print(
        f"paper 003 reactive re-grasp: {len(specs) // 2} grasps per arm, "
        f"{len(specs)} in all, seed {args.seed}, {args.workers} worker(s)",
        file=sys.stderr,
    )
    started = time.perf_counter()
    records = run_trials(specs, workers=args.workers)
    data = write_report(
        records,
        args.report,
        seed=args.seed,
        trials=args.trials,
        wall_s=time.perf_counter() - started,
    )
    print(f"report: {args.report / 'README.md'}", file=sys.stderr)
    json.dump(data, sys.stdout)
    sys.stdout.write("\n")
    return 0
