"""``graspio emulate DEVICE`` options, generated from the device registry's schema.

Every device kind in `graspio.emulators.registry.KINDS` gets a subcommand whose options are its
schema's command-line options (``--name`` for an option ``name``, ``--no-name`` for a switch
that is on by default), each checked by an argparse ``type`` function that is the option's own
parser, so a bad value is refused in the registry's words, exactly as a URL query or a scene
table refuses it. With no option the plant shows nothing (no object, surface, contact or target).
Checks across options (distinct slave ids, a bridge's pins) run before anything is built.
Building the parsers imports no firmware.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from graspio.emulators.device_options import CLI, DeviceKind, Option
from graspio.emulators.registry import KINDS
from graspio.protocols.errors import CommandRangeError
from graspio.tools import options


def add_parsers(devices: Any, add_common: Callable[[argparse.ArgumentParser], None]) -> None:
    """One subcommand per registered kind, in the registry's order."""
    for kind in KINDS.values():
        parser = devices.add_parser(
            kind.name,
            help=kind.summary,
            description=f"{kind.summary}. Options (from the device registry): "
            f"{kind.option_list(CLI)}.",
        )
        add_device_options(parser, kind)
        add_common(parser)
        parser.set_defaults(run=_run, check=check_device, kind=kind, usage_parser=parser)


def add_device_options(parser: argparse.ArgumentParser, kind: DeviceKind) -> None:
    """``kind``'s command-line options; each argparse default is None so that the registry,
    not the parser, fills in what was not given."""
    for option in kind.options_in(CLI):
        help_text = f"{option.help} ({_default(option)})"
        if option.type is bool:
            action = "store_false" if option.default is True else "store_true"
            if option.default is True:
                help_text = f"leave out: {option.help} (on by default)"
            parser.add_argument(
                option.flag, dest=option.name, action=action, default=None, help=help_text
            )
            continue
        parser.add_argument(
            option.flag,
            dest=option.name,
            type=options.from_parser(option.parse, option.name),
            action="append" if option.repeat else "store",
            metavar=option.metavar or _metavar(option),
            help=help_text,
        )


def _default(option: Option) -> str:
    if option.type is bool:
        return "on by default" if option.default else "off by default"
    if option.default is None:
        return "default: none"
    default = option.default
    shown = ", ".join(map(str, default)) if isinstance(default, tuple) else str(default)
    return f"default {shown}"


def _metavar(option: Option) -> str:
    if option.choices is not None:
        return "{" + ",".join(str(c) for c in option.choices) + "}"
    return option.name.upper()


def check_device(args: argparse.Namespace) -> None:
    """The parsed options as the registry's config (``args.config``), checked as a whole."""
    kind: DeviceKind = args.kind
    given = {option.name: getattr(args, option.name) for option in kind.options_in(CLI)}
    try:
        args.config = kind.config(given, CLI)
    except CommandRangeError as err:
        raise argparse.ArgumentTypeError(str(err)) from None


def _run(args: argparse.Namespace) -> int:
    from graspio.tools import emulate_devices  # noqa: PLC0415 (firmware: only to serve)
    from graspio.tools.emulate import serve  # noqa: PLC0415 (emulate imports this module)

    device, baud = emulate_devices.build(args.kind, args.config)
    return serve(device, args.link, parser=args.usage_parser, baud=baud)
