"""``graspio bench NAME [--json]``: benchmarks. Results on stdout; progress on stderr.

The options of every benchmark are here and checked before anything runs; each benchmark's
module (and what it imports: the world, python-can, pymodbus) is loaded only when it runs.

A benchmark states its targets as ``"targets": {figure: {"at_least": x}}`` (or ``"at_most"``);
the result reports each as ``{"target": x, "measured": y, "met": bool}`` and the command exits
3 when any is missed (0 when all are met), so a script or CI sees it without parsing.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from typing import Any

from graspio.tools import options

EXIT_TARGET_MISSED = 3

steps = options.int_in(1, what="steps")
repeats = options.int_in(1, what="repeats")
rounds = options.int_in(1, what="rounds")
count = options.int_in(0, what="count")


def add_parser(commands: Any) -> None:
    parser = commands.add_parser(
        "bench",
        help="measure throughput against the emulators",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    names = parser.add_subparsers(dest="bench", required=True, metavar="NAME")

    robotiq = _bench(names, "robotiq", "Robotiq status polls per second over a pty")
    robotiq.add_argument("--rounds", type=rounds, default=5, help="interleaved rounds (default 5)")
    robotiq.add_argument(
        "--seconds",
        type=options.positive_seconds,
        default=1.0,
        help="seconds per client per round (default 1)",
    )

    barrett = _bench(names, "barrett", "Barrett hand update() rates, in process and slcan")
    barrett.add_argument("--rounds", type=rounds, default=3, help="interleaved rounds (default 3)")
    barrett.add_argument(
        "--seconds",
        type=options.positive_seconds,
        default=1.0,
        help="seconds per measurement per round (default 1)",
    )

    sensors = _bench(names, "sensors", "framed decode, proximity stream, VL6180X bridges")
    sensors.add_argument(
        "--stream-seconds",
        type=options.positive_seconds,
        default=10.0,
        help="proximity stream length (10 s)",
    )
    sensors.add_argument(
        "--seconds",
        type=options.positive_seconds,
        default=2.0,
        help="seconds per other measurement (2)",
    )

    world = _bench(names, "world", "world steps per second, lock-step grasp speed-up")
    world.add_argument("--steps", type=steps, default=1200, help="steps per measurement (1200)")
    world.add_argument("--repeats", type=repeats, default=3, help="repeats, median taken (3)")
    world.add_argument(
        "--grasp-s",
        type=options.positive_seconds,
        default=5.0,
        help="simulated length of the grasp (5 s)",
    )
    world.add_argument(
        "--quick", action="store_true", help="a few steps, one short grasp: a smoke test"
    )
    demo = _bench(names, "demo", "real-time demo success rate, quiet and beside CPU hogs")
    demo.add_argument("--runs", type=count, default=5, help="quiet runs (default 5)")
    demo.add_argument("--loaded-runs", type=count, default=20, help="loaded runs (default 20)")
    demo.add_argument("--hogs", type=count, default=2, help="CPU hogs beside a loaded run (2)")
    bench_runner = _bench(names, "runner", "experiment runner trials per second, local vs Ray")
    bench_runner.add_argument(
        "--workers",
        type=options.int_in(1, what="workers"),
        default=2,
        help="local worker processes and local Ray CPUs (default 2)",
    )
    parser.set_defaults(run=run)


def _bench(names: Any, name: str, help_text: str) -> argparse.ArgumentParser:
    parser: argparse.ArgumentParser = names.add_parser(name, help=help_text)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.set_defaults(module=f"graspio.tools.bench_{name}")
    return parser


def judge_targets(result: dict[str, Any]) -> bool:
    """Replace ``result["targets"]`` (figure -> {"at_least" | "at_most": x}) by each target with
    what was measured and whether it was met; True when every one was."""
    stated: dict[str, dict[str, float]] = result.get("targets", {})
    judged: dict[str, dict[str, Any]] = {}
    for name, bound in stated.items():
        measured = result.get(name)
        if "at_least" in bound:
            target, met = bound["at_least"], measured is not None and measured >= bound["at_least"]
        else:
            target, met = bound["at_most"], measured is not None and measured <= bound["at_most"]
        judged[name] = {
            "target": target,
            "kind": "at_least" if "at_least" in bound else "at_most",
            "measured": measured,
            "met": bool(met),
        }
    if stated:
        result["targets"] = judged
    return all(t["met"] for t in judged.values())


def run(args: argparse.Namespace) -> int:
    measure = importlib.import_module(args.module).measure
    result: dict[str, Any] = measure(args)
    met = judge_targets(result)
    if args.json:
        json.dump(result, sys.stdout)
        sys.stdout.write("\n")
    else:
        width = max(len(key) for key in result)
        for key, value in result.items():
            if key == "targets":
                continue
            shown = f"{value:.4g}" if isinstance(value, float) else str(value)
            print(f"{key:<{width}}  {shown}")
        for name, t in result.get("targets", {}).items():
            sign = ">=" if t["kind"] == "at_least" else "<="
            verdict = "met" if t["met"] else "MISSED"
            print(f"target {name} {sign} {t['target']:g}: {verdict}")
    sys.stdout.flush()
    if not met:
        missed = [n for n, t in result["targets"].items() if not t["met"]]
        print(f"graspio bench {args.bench}: missed target(s): {', '.join(missed)}", file=sys.stderr)
        return EXIT_TARGET_MISSED
    return 0
