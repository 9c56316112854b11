"""The ``graspio`` command: emulate, demo, experiment, bench.

Only the command named on the line is imported: pybullet, matplotlib, python-can and the world
load inside the commands that use them, so ``--help``, ``--version`` and usage errors answer at
once. Exit status: 0 done, 1 failed, 2 usage error (refused before any work), 3 a benchmark
missed a target it states, 130 interrupted (SIGINT or SIGTERM; ``emulate`` exits 0, its
contract), 141 standard output closed early (``graspio bench world --json | head -c 1``).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import signal
import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from types import FrameType

from graspio.tools import emulate_world

# name -> (module with add_parser, one line for `graspio --help`)
COMMANDS: dict[str, tuple[str, str]] = {
    "emulate": ("graspio.tools.emulate", "serve an emulated device on a pty"),
    "demo": (
        "graspio.tools.demo",
        "one reactive tactile re-grasp (paper 003) on the built-in emulated world",
    ),
    "experiment": ("graspio.tools.experiment", "run a paper's experiment in lock-step"),
    "bench": ("graspio.tools.bench", "measure throughput against the emulators"),
}
LEVELS = ("DEBUG", "INFO", "WARNING", "ERROR")
THIRD_PARTY_LEVEL = logging.WARNING
"""python-can, matplotlib, pymodbus and the rest log through the root logger at this level,
whatever graspio's own level is: ``-v`` is graspio's debug output, not theirs."""
EXIT_INTERRUPTED = 130
EXIT_BROKEN_PIPE = 128 + signal.SIGPIPE

_log = logging.getLogger("graspio")


def _level(text: str) -> int:
    name = text.upper()
    if name not in LEVELS:
        raise argparse.ArgumentTypeError(f"{text!r} is not one of {', '.join(LEVELS)}")
    level: int = logging.getLevelName(name)
    return level


class _Version(argparse.Action):
    """``--version``: the installed package's version, read only when asked (importlib.metadata
    takes a tenth of a second to import)."""

    def __call__(self, parser: argparse.ArgumentParser, *_args: object, **_kw: object) -> None:
        import importlib.metadata  # noqa: PLC0415

        print(f"graspio {importlib.metadata.version('graspio')}")
        parser.exit()


def global_options() -> argparse.ArgumentParser:
    """The options that come before the command (also before ``emulate ... --world``)."""
    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument(
        "--version", action=_Version, nargs=0, help="show graspio's version and exit"
    )
    loud = parser.add_mutually_exclusive_group()
    loud.add_argument(
        "-v", "--verbose", action="store_true", help="graspio's debug log (every emulated request)"
    )
    loud.add_argument("-q", "--quiet", action="store_true", help="warnings and errors only")
    loud.add_argument(
        "--log-level",
        type=_level,
        metavar="LEVEL",
        help=f"graspio's log level: {', '.join(LEVELS)}",
    )
    return parser


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; ``command``'s own options are built (its module imported) only when named, the
    others appear in ``--help`` by their one line. ``command="*"`` builds every one."""
    parser = argparse.ArgumentParser(
        prog="graspio",
        description="Drivers and faithful emulators for the sensors and hands robots grasp with.",
        epilog="Exit status: 0 done, 1 failed, 2 usage error, 3 a benchmark missed its target, "
        "4 the demo's world faulted, 130 interrupted.",
        parents=[global_options()],
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        if command in (name, "*"):
            importlib.import_module(module).add_parser(commands)
        else:
            commands.add_parser(name, help=help_text)
    if "emulate" in commands.choices and command in ("emulate", "*"):
        commands.choices["emulate"].epilog = (
            "Devices fed by a simulated world, several on one world: "
            f"{emulate_world.USAGE} (see graspio emulate --world SCENE --help)."
        )
    return parser


def split_argv(argv: Sequence[str]) -> tuple[list[str], str | None, list[str]]:
    """``[global options] COMMAND rest`` -> (global options, COMMAND or None, rest)."""
    valued = ("--log-level",)
    i = 0
    while i < len(argv):
        arg = argv[i]
        if not arg.startswith("-"):
            return list(argv[:i]), arg, list(argv[i + 1 :])
        i += 2 if arg in valued else 1
    return list(argv), None, []


def main(argv: Sequence[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    head, command, rest = split_argv(argv)
    try:
        with _sigterm_interrupts():
            return _run(head, command, rest)
    except KeyboardInterrupt:
        return _interrupted(command)
    except BrokenPipeError:
        # The reader went away (`| head`): say nothing more, and keep the interpreter's last
        # flush of stdout from raising again on the closed pipe.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
        return EXIT_BROKEN_PIPE
    except Exception as err:
        # A cleanup that fails while an interrupt unwinds (a driver resetting a buffer the
        # interrupted frame still views) raises its own error with the interrupt as context:
        # it is still the interrupt that ended the command.
        if not _caused_by_interrupt(err):
            raise
        _log.debug("while interrupted: %r", err)
        return _interrupted(command)


def _interrupted(command: str | None) -> int:
    print(f"graspio{' ' + command if command else ''}: interrupted", file=sys.stderr)
    return 0 if command == "emulate" else EXIT_INTERRUPTED


def _caused_by_interrupt(err: BaseException) -> bool:
    seen: set[int] = set()
    link: BaseException | None = err
    while link is not None and id(link) not in seen:
        if isinstance(link, KeyboardInterrupt):
            return True
        seen.add(id(link))
        link = link.__context__
    return False


def _run(head: list[str], command: str | None, rest: list[str]) -> int:
    # `emulate DEVICE [DEVICE ...] --world ...` takes several device names, which argparse's
    # per-device subcommands cannot: it has its own parser.
    world = emulate_world.world_argv([command, *rest]) if command == "emulate" else None
    if world is not None:
        options = global_options()
        options.prog = "graspio"
        globals_ = options.parse_args(head)
        world_parser = emulate_world.build_parser()
        world_args = world_parser.parse_args(world)
        configure_logging(_chosen_level(globals_, verbose=world_args.verbose))
        return emulate_world.run(world_args, world_parser)
    parser = build_parser(command)
    args = parser.parse_args([*head, *([command] if command else []), *rest])
    check = getattr(args, "check", None)
    if check is not None:
        # Checks across options (an object wider than the chosen gripper opens, a report folder
        # that cannot be written), still before any work.
        try:
            check(args)
        except argparse.ArgumentTypeError as err:
            getattr(args, "usage_parser", parser).error(str(err))
    configure_logging(_chosen_level(args))
    result: int = args.run(args)
    return result


def _chosen_level(args: argparse.Namespace, *, verbose: bool = False) -> int:
    if args.verbose or verbose:
        return logging.DEBUG
    if args.quiet:
        return logging.WARNING
    level: int = args.log_level if args.log_level is not None else logging.INFO
    return level


class _GraspioHandler(logging.StreamHandler):  # type: ignore[type-arg]
    """Writes to whatever ``sys.stderr`` is when a record comes (tests swap it)."""

    def __init__(self) -> None:
        super().__init__()
        self.setFormatter(logging.Formatter("graspio %(levelname)s %(name)s: %(message)s"))

    def emit(self, record: logging.LogRecord) -> None:
        self.setStream(sys.stderr)
        super().emit(record)


def configure_logging(level: int) -> None:
    """graspio's loggers at ``level``; everyone else's (the root) at `THIRD_PARTY_LEVEL`."""
    root = logging.getLogger()
    for logger in (_log, root):
        for handler in list(logger.handlers):
            if isinstance(handler, _GraspioHandler):
                logger.removeHandler(handler)
    _log.setLevel(level)
    _log.addHandler(_GraspioHandler())
    _log.propagate = False
    root.setLevel(THIRD_PARTY_LEVEL)
    root.addHandler(_GraspioHandler())


@contextmanager
def _sigterm_interrupts() -> Iterator[None]:
    """SIGTERM ends a command the way Ctrl-C does (KeyboardInterrupt: finally blocks run,
    workers and daemons are stopped); the previous handler comes back on exit."""

    def interrupt(signum: int, _frame: FrameType | None) -> None:
        raise KeyboardInterrupt(f"signal {signum}")

    try:
        previous = signal.signal(signal.SIGTERM, interrupt)
    except ValueError:  # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
