"""The ``graspio`` command: emulate, demo, experiment, bench."""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence

from graspio.tools import bench, demo, emulate, emulate_world, experiment


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="graspio",
        description="Drivers and faithful emulators for the sensors and hands robots grasp with.",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log more to standard error")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    emulate.add_parser(commands)
    emulate_parser = commands.choices["emulate"]
    emulate_parser.epilog = (
        "Devices fed by a simulated world, several on one world: "
        f"{emulate_world.USAGE} (see graspio emulate --world SCENE --help)."
    )
    demo.add_parser(commands)
    experiment.add_parser(commands)
    bench.add_parser(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    # `emulate DEVICE [DEVICE ...] --world ...` takes several device names, which argparse's
    # per-device subcommands cannot: it has its own parser.
    world = emulate_world.world_argv(argv)
    if world is not None:
        rest, verbose = world
        world_parser = emulate_world.build_parser()
        world_args = world_parser.parse_args(rest)
        _log_to_stderr(verbose or world_args.verbose)
        return emulate_world.run(world_args, world_parser)
    parser = build_parser()
    args = parser.parse_args(argv)
    _log_to_stderr(args.verbose)
    result: int = args.run(args)
    return result


def _log_to_stderr(verbose: bool) -> None:
    logging.basicConfig(
        level=logging.DEBUG if verbose else logging.INFO,
        stream=sys.stderr,
        format="graspio %(levelname)s %(name)s: %(message)s",
    )
