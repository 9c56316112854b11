"""``graspio bench NAME [--json]``: benchmarks. Results on stdout; progress on stderr."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from graspio.tools import bench_barrett, bench_robotiq, bench_sensors, bench_world


def add_parser(commands: Any) -> None:
    parser = commands.add_parser("bench", help="measure throughput against the emulators")
    names = parser.add_subparsers(dest="bench", required=True, metavar="NAME")
    bench_robotiq.add_parser(names)
    bench_barrett.add_parser(names)
    bench_sensors.add_parser(names)
    bench_world.add_parser(names)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    result: dict[str, Any] = args.measure(args)
    if args.json:
        json.dump(result, sys.stdout)
        sys.stdout.write("\n")
    else:
        width = max(len(key) for key in result)
        for key, value in result.items():
            shown = f"{value:.4g}" if isinstance(value, float) else str(value)
            print(f"{key:<{width}}  {shown}")
    return 0
