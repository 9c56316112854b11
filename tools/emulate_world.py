"""``graspio emulate DEVICE [DEVICE ...] --world SCENE``: devices fed by one pybullet world.

The scene (a shipped name or a ``.toml`` path) is built with the world's time on the host clock
(``time.monotonic``); each named device gets the plant the scene's hand gives it and the scene's
``[devices.NAME]`` options. Every device has its own pty, and all of them are served by one
`PtyGroup` whose ``tick`` steps the world in real time, so every pybullet call happens on the
group's one thread.

With one device the single-device contract holds (tools/emulate.py ``serve``): the port path (or
the ``--link`` path) is the first line of standard output. With several, each device's path is
printed on its own line in the order named, and ``--link`` names an existing folder in which each
device's link is ``FOLDER/DEVICE``. Logs go to standard error. SIGINT or SIGTERM closes the group
(removing the links) and the world, and the daemon exits 0; a signal while the world is still
being built cancels the build and ends it the same way. Bad arguments exit 2, as argparse's do:
a device the scene's hand does not feed, an unknown scene, ``--link`` not a folder or refused.

argparse subcommands take one device name, so ``graspio`` routes an ``emulate`` command line that
carries ``--world`` here (`world_argv`) before its normal subparsers see it.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from graspio.emulators.device_options import TIMING
from graspio.tools import options
from graspio.tools.console import stop_on_signals

if TYPE_CHECKING:
    from graspio.emulators.hosts.pty_host import PtyGroup

log = logging.getLogger("graspio.emulate")

USAGE = (
    "graspio emulate DEVICE [DEVICE ...] --world NAME_OR_FILE [--link PATH] "
    "[--timing {reference,fast}] [--seed N]"
)


def world_argv(argv: Sequence[str]) -> list[str] | None:
    """If ``argv`` (the command line from the command on, global options removed) is
    ``emulate ... --world ...``, the arguments after ``emulate``; else None."""
    if not argv or argv[0] != "emulate":
        return None
    rest = list(argv[1:])
    if any(a == "--world" or a.startswith("--world=") for a in rest):
        return rest
    return None


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="graspio emulate",
        usage=USAGE,
        description="Serve devices fed by one simulated world, each on its own pty.",
        epilog="One device: its port path (or --link) is the first line of standard output. "
        "Several: one path per line in the order named, and --link names a folder.",
    )
    parser.add_argument(
        "devices", nargs="+", metavar="DEVICE", help="a device the scene's hand feeds"
    )
    parser.add_argument(
        "--world",
        required=True,
        metavar="NAME_OR_FILE",
        help="a shipped scene name (e.g. paper003) or a scene .toml file",
    )
    parser.add_argument(
        "--link",
        metavar="PATH",
        help="one device: also make a symlink to its port at PATH; several: PATH is an "
        "existing folder and each device's link is PATH/DEVICE",
    )
    parser.add_argument(
        "--timing",
        choices=TIMING.choices,
        default=TIMING.default,
        help=TIMING.help,
    )
    parser.add_argument(
        "--seed",
        type=options.integer,
        metavar="N",
        help="noise seed for every device (default: the scene's)",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="log more to standard error")
    return parser


def _links(args: argparse.Namespace, parser: argparse.ArgumentParser) -> list[Path | None]:
    names: list[str] = args.devices
    if len(set(names)) != len(names):
        parser.error(f"a device is named twice: {' '.join(names)}")
    if args.link is None:
        return [None] * len(names)
    if len(names) == 1:
        return [Path(args.link)]
    folder = Path(args.link)
    if not folder.is_dir():
        parser.error(f"--link {args.link}: with several devices it must name an existing folder")
    return [folder / name for name in names]


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    """Build the world, serve the devices until SIGINT/SIGTERM, then close everything."""
    # Imported here: the world imports pybullet, which no other graspio command needs.
    from graspio.emulators.hosts.pty_host import PtyGroup, PtyHost  # noqa: PLC0415
    from graspio.emulators.hosts.pty_link import LinkRefusedError  # noqa: PLC0415
    from graspio.emulators.world.build import BuildCancelledError, build_world  # noqa: PLC0415
    from graspio.emulators.world.realtime import RealtimeStepper  # noqa: PLC0415
    from graspio.emulators.world.scene import SceneError, load_scene  # noqa: PLC0415
    from graspio.tools.world_devices import build_device  # noqa: PLC0415

    names: list[str] = args.devices
    links = _links(args, parser)
    try:
        scene = load_scene(args.world)
    except SceneError as err:
        parser.error(str(err))
    seed = scene.seed if args.seed is None else args.seed
    # Signals are taken from here on: one that comes while the world is built cancels the
    # build (checked between bodies, wire segments and settle slices) and the daemon ends 0, as
    # it does when signalled while serving, instead of building on for minutes or dying half
    # set up.
    with stop_on_signals() as stop, contextlib.ExitStack() as stack:
        log.debug("building world %s (a signal from now on cancels the build)", scene.name)
        try:
            built = stack.enter_context(build_world(scene, start_s=time.monotonic(), cancel=stop))
        except BuildCancelledError:
            return 0  # the signal handler has logged it; nothing else to say
        except SceneError as err:
            parser.error(str(err))
        fed = built.devices()
        missing = [name for name in names if name not in fed]
        if missing:
            hand = "no hand" if scene.hand is None else f"the {scene.hand.model} hand"
            parser.error(
                f"scene {scene.name!r} ({hand}) does not feed {', '.join(missing)}; "
                f"it feeds: {', '.join(fed) or 'nothing'}"
            )
        now = time.monotonic()
        try:
            devices = [
                build_device(
                    name,
                    built.plant(name),
                    scene.device_options(name),
                    timing=args.timing,
                    start_s=now,
                    seed=seed,
                )
                for name in names
            ]
        except SceneError as err:
            parser.error(str(err))
        # Every device is held to the world's time and advanced before each physics step
        # (RealtimeStepper.sync), so a late loop never runs firmware ticks against physics it
        # has not stepped yet: the stepper comes first, the hosts serve what it returns.
        stepper = RealtimeStepper(built.world)
        try:
            hosts = [
                stack.enter_context(PtyHost(stepper.sync(device), link=link))
                for device, link in zip(devices, links, strict=True)
            ]
        except LinkRefusedError as err:
            parser.error(f"--link: {err}")
        except OSError as err:
            parser.error(f"cannot serve on a pty: {err}")
        failed = threading.Event()

        def tick() -> float:
            try:
                return stepper.tick()
            except Exception:
                log.exception("the world failed; shutting down")
                failed.set()
                raise

        group = stack.enter_context(PtyGroup(hosts, name="graspio-world", tick=tick))
        stepper.wake = group.wake
        _serve(
            group,
            names=names,
            links=links,
            scene=scene.name,
            timing=args.timing,
            failed=failed,
            stop=stop,
        )
    return 1 if failed.is_set() else 0


def _serve(
    group: PtyGroup,
    *,
    names: Sequence[str],
    links: Sequence[Path | None],
    scene: str,
    timing: str,
    failed: threading.Event,
    stop: threading.Event,
) -> None:
    """Start ``group``, print the paths in order, serve until ``stop`` (SIGINT/SIGTERM) or
    ``failed`` (the world failed, or every device did)."""
    group.start()
    for name, host, link in zip(names, group.hosts, links, strict=True):
        print(host.path if link is None else link, flush=True)
        log.info(
            "%s on %s%s, fed by world %s, %s timing",
            name,
            host.path,
            f" (link {link})" if link is not None else "",
            scene,
            timing,
        )
    while not stop.wait(0.5) and not failed.is_set():
        if all(host.closed for host in group.hosts):
            log.error("every device has stopped; shutting down")
            failed.set()
