"""``graspio experiment NAME``: the papers' experiments on the built-in emulated world.

``graspio experiment reactive-regrasp [--trials N] [--seed S] [--engine local|ray]
[--address ADDR] [--workers W] [--resume] [--report DIR]`` runs paper 003's Tables II-IV
("Reactive grasping using high-resolution tactile sensors", Fraunhofer IFF, Magdeburg; the copy
graspio works from, 003_13855e38aa0055aa.txt, names no authors) in lock-step: by default Table
II's trials (417 grasps per arm), ``--trials N`` for N per cell instead; both arms, on the
experiment runner's engine (``local``: W worker processes, 1 by default; ``ray``: a local Ray
with W CPUs, the machine's by default, or the Ray cluster at ADDR), a progress bar on standard
error, the report (Markdown, PNG, summary.json) in DIR. The summary goes to standard output as
one line of JSON.

Each finished trial is appended to DIR/trials.jsonl as it comes in (its first line names the
experiment, its parameters and seed). Ctrl-C or SIGTERM stops the workers at once and writes the
trials finished so far to DIR/trials.json, with a summary.json marked ``"interrupted": true``;
the exit status is then 130. ``--resume`` runs only the trials DIR/trials.jsonl does not hold
yet, and refuses a journal made with other parameters or another seed.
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
from graspio.tools.runner_engines import ENGINES, EngineUnavailableError, import_ray, make_engine

DEFAULT_REPORT = Path("graspio-reports") / "reactive-regrasp"
JOURNAL = "trials.jsonl"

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
        "--engine",
        choices=ENGINES,
        default="local",
        help="where trials run: local processes (default) or Ray (pip install 'graspio[ray]')",
    )
    regrasp.add_argument(
        "--address",
        default=None,
        metavar="ADDR",
        help="with --engine ray: the Ray cluster to join (default: start a local Ray)",
    )
    regrasp.add_argument(
        "--workers",
        type=options.int_in(1, what="workers"),
        default=None,
        metavar="W",
        help="worker processes (local: default 1) or CPUs of the local Ray (default: all)",
    )
    regrasp.add_argument(
        "--resume",
        action="store_true",
        help="run only the trials DIR/trials.jsonl does not hold yet (same parameters and seed)",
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
    if args.address is not None and args.engine != "ray":
        raise argparse.ArgumentTypeError("--address is for --engine ray")
    if args.engine == "ray":
        try:
            import_ray()
        except EngineUnavailableError as err:
            raise argparse.ArgumentTypeError(str(err)) from None
    if args.resume:
        from graspio.tools import runner  # noqa: PLC0415
        from graspio.tools.regrasp_experiment import experiment  # noqa: PLC0415
        from graspio.tools.runner_journal import JournalError  # noqa: PLC0415

        planned = experiment(args.specs, seed=args.seed, trials=args.trials)
        try:
            runner.check_resume(planned, args.report / JOURNAL)
        except JournalError as err:
            raise argparse.ArgumentTypeError(str(err)) from None


def run_reactive_regrasp(args: argparse.Namespace) -> int:
    from graspio.tools import runner  # noqa: PLC0415
    from graspio.tools.regrasp_experiment import experiment, records_of  # noqa: PLC0415
    from graspio.tools.regrasp_report import (  # noqa: PLC0415 (matplotlib: only to report)
        write_partial,
        write_report,
    )

    specs = args.specs
    engine = make_engine(args.engine, workers=args.workers, address=args.address)
    planned = experiment(specs, seed=args.seed, trials=args.trials)
    print(
        f"paper 003 reactive re-grasp: {len(specs) // 2} grasps per arm, "
        f"{len(specs)} in all, seed {args.seed}, {engine.describe()}",
        file=sys.stderr,
    )
    started = time.perf_counter()
    journal = args.report / JOURNAL
    try:
        outcome = runner.run(planned, engine, journal=journal, resume=args.resume)
    except runner.Interrupted as stop:
        kept = records_of(stop.outcome)
        data = write_partial(
            kept,
            args.report,
            seed=args.seed,
            trials=args.trials,
            planned=len(specs),
            wall_s=time.perf_counter() - started,
        )
        print(
            f"graspio experiment: interrupted; {len(kept)} of {len(specs)} trials kept in "
            f"{journal}; --resume runs the rest",
            file=sys.stderr,
        )
        json.dump(data, sys.stdout)
        sys.stdout.write("\n")
        return 130
    if outcome.resumed:
        print(f"resumed: {outcome.resumed} trial(s) from {journal}", file=sys.stderr)
    data = write_report(
        records_of(outcome),
        args.report,
        seed=args.seed,
        trials=args.trials,
        wall_s=time.perf_counter() - started,
    )
    print(f"report: {args.report / 'README.md'}", file=sys.stderr)
    json.dump(data, sys.stdout)
    sys.stdout.write("\n")
    return 0
