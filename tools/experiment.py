"""``graspio experiment NAME``: the papers' experiments on the built-in emulated world.

``graspio experiment reactive-regrasp [--trials N] [--seed S] [--workers W] [--report DIR]``
runs paper 003's Tables II-IV ("Reactive grasping using high-resolution tactile sensors",
Fraunhofer IFF, Magdeburg; the copy graspio works from, 003_13855e38aa0055aa.txt, names no
authors) in lock-step: by default Table II's trials (417 grasps per arm), ``--trials N`` for N
per cell instead; both arms, W worker processes, a progress bar on standard error, the report
(Markdown, PNG, summary.json) in DIR. The summary goes to standard output as one line of JSON.

Each finished trial is appended to DIR/trials.partial.jsonl as it comes in. Ctrl-C or SIGTERM
stops the workers at once and writes the trials finished so far to DIR/trials.json, with a
summary.json marked ``"interrupted": true``; the exit status is then 130.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from graspio.tools import options
from graspio.tools.regrasp_names import CONFIG_NAMES, OBJECTS

DEFAULT_REPORT = Path("graspio-reports") / "reactive-regrasp"

object_name = options.choice_of(OBJECTS, "object")
config_name = options.choice_of(CONFIG_NAMES, "configuration")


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
        type=options.int_in(1, what="trials"),
        default=None,
        metavar="N",
        help="grasps per object and configuration (default: Table II's)",
    )
    regrasp.add_argument(
        "--seed", type=options.integer, default=0, metavar="S", help="run seed (default 0)"
    )
    regrasp.add_argument(
        "--workers",
        type=options.int_in(1, what="workers"),
        default=1,
        metavar="W",
        help="worker processes (default 1)",
    )
    regrasp.add_argument(
        "--report",
        type=options.report_folder,
        default=None,
        metavar="DIR",
        help=f"report folder, made if missing (default {DEFAULT_REPORT})",
    )
    regrasp.add_argument(
        "--objects",
        nargs="+",
        type=object_name,
        default=None,
        metavar="OBJ",
        help=f"only these objects ({OBJECTS[0]}..{OBJECTS[-1]})",
    )
    regrasp.add_argument(
        "--configs",
        nargs="+",
        type=config_name,
        default=None,
        metavar="CONFIG",
        help="only these configurations (e.g. 'y 30 %%', 'β 20°' or 'beta 20', 'y beta 10')",
    )
    regrasp.set_defaults(run=run_reactive_regrasp, check=check_reactive_regrasp)


def check_reactive_regrasp(args: argparse.Namespace) -> None:
    if args.report is None:
        args.report = options.writable_folder(DEFAULT_REPORT)
    # Imported only now that the options are good: the trials bring in the world (pybullet).
    from graspio.tools.regrasp_experiment import trial_specs  # noqa: PLC0415

    try:
        args.specs = trial_specs(args.seed, args.trials, objects=args.objects, configs=args.configs)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    if not args.specs:
        raise argparse.ArgumentTypeError(
            "no trials: Table II has none for these objects and configurations (n/a cells)"
        )


def run_reactive_regrasp(args: argparse.Namespace) -> int:
    from graspio.tools.regrasp_experiment import Interrupted, run_trials  # noqa: PLC0415
    from graspio.tools.regrasp_report import (  # noqa: PLC0415 (matplotlib: only to report)
        write_partial,
        write_report,
    )

    specs = args.specs
    print(
        f"paper 003 reactive re-grasp: {len(specs) // 2} grasps per arm, "
        f"{len(specs)} in all, seed {args.seed}, {args.workers} worker(s)",
        file=sys.stderr,
    )
    started = time.perf_counter()
    partial = args.report / "trials.partial.jsonl"
    try:
        records = run_trials(specs, workers=args.workers, journal=partial)
    except Interrupted as stop:
        data = write_partial(
            stop.records,
            args.report,
            seed=args.seed,
            trials=args.trials,
            planned=len(specs),
            wall_s=time.perf_counter() - started,
        )
        print(
            f"graspio experiment: interrupted; {len(stop.records)} of {len(specs)} trials kept "
            f"in {args.report / 'trials.json'}",
            file=sys.stderr,
        )
        json.dump(data, sys.stdout)
        sys.stdout.write("\n")
        return 130
    data = write_report(
        records,
        args.report,
        seed=args.seed,
        trials=args.trials,
        wall_s=time.perf_counter() - started,
    )
    partial.unlink(missing_ok=True)
    print(f"report: {args.report / 'README.md'}", file=sys.stderr)
    json.dump(data, sys.stdout)
    sys.stdout.write("\n")
    return 0
