"""The typed option schema of a device kind (`Option`) and the kind itself (`DeviceKind`).

Every consumer reads it and keeps no list or default of its own: the ``graspio://NAME?key=value``
URL query (emulators/catalog.py), ``graspio emulate DEVICE --option`` (tools/emulate*.py, whose
argparse options are generated from the schema), a scene's ``[devices.NAME]`` table and the
world's device builders (tools/world_devices.py), and the world bench (tools/bench_world.py).

An `Option` is accepted in some of three places (its ``scope``): ``url`` and ``cli`` (a device
served alone, on an analytic plant the options place) and ``scene`` (a device fed by a world,
whose plant the world gives). Options of the world's plant (``finger``, ``max_range_mm``) are
read by emulators/world; they are listed here so a scene error names them too. A bad value is
the same `OptionError` (a `CommandRangeError`, so a ValueError) wherever it was written.

Importing this module imports no firmware and no numpy: ``graspio emulate --help`` reads it.
The entries themselves, the one registry, are in `graspio.emulators.registry`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from graspio.emulators.device import ByteDevice
from graspio.protocols.errors import CommandRangeError

URL, CLI, SCENE = "url", "cli", "scene"
STANDALONE = frozenset({URL, CLI})
"""Options of a device served alone: its analytic plant, its timing, its noise seed."""
EVERYWHERE = frozenset({URL, CLI, SCENE})
WORLD = frozenset({SCENE})
"""Options of the world's plant for the device (read by emulators/world)."""

_TRUE = ("1", "true", "yes", "on", "")
_FALSE = ("0", "false", "no", "off")

Config = dict[str, Any]
"""Option name -> value, every option of the scope present (its default when not given;
repeatable options as tuples)."""


class OptionError(CommandRangeError):
    """A device option that is unknown or out of its range: the same words from a URL, the
    command line or a scene."""


@dataclass(frozen=True, slots=True)
class Option:
    """One device option. ``name`` is the URL and scene key; the command line's flag is
    ``--name`` with ``-`` for ``_`` (``--no-name`` for a boolean that defaults to on).
    ``default`` None: absent unless given (for a plant option: nothing placed). ``what`` names
    the value in range messages (``distance (mm) -1 must be >= 0``)."""

    name: str
    type: type
    help: str
    unit: str = ""
    default: Any = None
    low: float | None = None
    high: float | None = None
    choices: tuple[Any, ...] | None = None
    repeat: bool = False
    scope: frozenset[str] = EVERYWHERE
    what: str = ""
    metavar: str | None = None

    @property
    def flag(self) -> str:
        stem = self.name.replace("_", "-")
        return f"--no-{stem}" if self.type is bool and self.default is True else f"--{stem}"

    @property
    def label(self) -> str:
        return self.what or (f"{self.name} ({self.unit})" if self.unit else self.name)

    def parse(self, text: str) -> Any:
        """One value from text (a URL query value, a command-line argument)."""
        if self.type is bool:
            if text.lower() in _TRUE:
                return True
            if text.lower() in _FALSE:
                return False
            raise OptionError(f"{text!r} is not a boolean")
        if self.type is int:
            try:
                value: Any = int(text, 10)
            except ValueError:
                raise OptionError(f"{text!r} is not an integer") from None
        elif self.type is float:
            try:
                value = float(text)
            except ValueError:
                raise OptionError(f"{text!r} is not a number") from None
        else:
            value = text
        return self.check(value)

    def check(self, value: Any) -> Any:
        """A typed value (a scene's TOML value) checked against type, range and choices."""
        if self.type is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, self.type) or (self.type is not bool and isinstance(value, bool)):
            raise OptionError(f"{value!r} is not a {self.type.__name__}")
        return self._in_range(value)

    def _in_range(self, value: Any) -> Any:
        if self.type is float and not math.isfinite(value):
            raise OptionError(f"{value!r} is not a finite number")
        if self.choices is not None and value not in self.choices:
            known = ", ".join(repr(c) for c in self.choices)
            raise OptionError(f"invalid choice: {value!r} (choose from {known})")
        low, high = self.low, self.high
        if (low is not None and value < low) or (high is not None and value > high):
            if self.type is int:
                bound = f"at least {low}" if high is None else f"in {low}..{high}"
                raise OptionError(f"{self.label} {value} must be {bound}")
            bound = f">= {low:g}" + ("" if high is None else f" and <= {high:g}")
            raise OptionError(f"{self.label} {value:g} must be {bound}")
        return value

    def describe(self) -> str:
        """One line: name, type and unit, default, range or choices, help."""
        kind = self.type.__name__ + (f", {self.unit}" if self.unit else "")
        kind += ", repeatable" if self.repeat else ""
        limits = ""
        if self.choices is not None:
            limits = "; one of " + ", ".join(str(c) for c in self.choices)
        elif self.low is not None or self.high is not None:
            low = "" if self.low is None else f"{self.low:g}"
            high = "" if self.high is None else f"{self.high:g}"
            limits = f"; {low}..{high}"
        default = "none" if self.default is None else str(self.default)
        return f"{self.name} ({kind}; default {default}{limits}): {self.help}"


Build = Callable[[Config, Any, str, float, int], ByteDevice]
"""(config, plant, timing, start_s, seed) -> the firmware, ready to serve."""


@dataclass(frozen=True, slots=True)
class DeviceKind:
    """A device graspio emulates: its firmware factory, its option schema, its plant.

    ``build`` makes the firmware from a config and a plant; ``analytic_plant`` the plant a
    device served alone reads (from its standalone options); ``plant_protocol`` names, lazily
    so no numpy is imported, the plant protocol the firmware reads (the analytic plant and the
    world's both implement it). ``rate_hz`` and ``sample`` say how often and what its firmware
    reads from the plant, for the world bench. ``check`` is what no one option can say alone
    (distinct slave ids). ``world``: a world can feed it; ``url``: ``graspio://NAME`` serves it.
    """

    name: str
    summary: str
    options: tuple[Option, ...]
    build: Build
    analytic_plant: Callable[[Config], Any]
    plant_protocol: Callable[[], type]
    rate_hz: float
    sample: Callable[[Any], Callable[[float], object]] | None = None
    check: Callable[[Config], None] | None = None
    world: bool = True
    url: bool = True
    baud: Callable[[Config], int | None] = field(default=lambda config: None)

    def options_in(self, scope: str) -> tuple[Option, ...]:
        return tuple(option for option in self.options if scope in option.scope)

    def option_list(self, scope: str) -> str:
        return ", ".join(option.name for option in self.options_in(scope))

    def config(self, values: Mapping[str, Any], scope: str) -> Config:
        """Every option of ``scope``: the given value (checked) or its default. Unknown names
        and bad values raise `OptionError` naming the device and listing its options."""
        known = {option.name: option for option in self.options_in(scope)}
        unknown = sorted(set(values) - set(known))
        if unknown:
            raise OptionError(
                f"{self.name}: unknown option(s) {', '.join(unknown)}; "
                f"its options: {self.option_list(scope)}"
            )
        config: Config = {}
        for name, option in known.items():
            if name not in values or values[name] is None:
                config[name] = option.default
                continue
            value = values[name]
            try:
                if option.repeat:
                    items = value if isinstance(value, list | tuple) else [value]
                    config[name] = tuple(_typed(option, item) for item in items)
                else:
                    config[name] = _typed(option, value)
            except OptionError as err:
                raise OptionError(f"{self.name} {name}: {err}") from None
        if self.check is not None:
            try:
                self.check(config)
            except CommandRangeError as err:
                raise OptionError(f"{self.name}: {err}") from None
        return config

    def from_query(self, query: Mapping[str, list[str]]) -> Config:
        """A URL query (``parse_qs`` shape, texts); a key given twice is refused unless the
        option repeats."""
        values: dict[str, Any] = {}
        for key, texts in query.items():
            option = next((o for o in self.options_in(URL) if o.name == key), None)
            if option is not None and not option.repeat and len(texts) > 1:
                raise OptionError(f"{self.name}: query key {key!r} given {len(texts)} times")
            values[key] = texts if option is None or option.repeat else texts[0]
        return self.config(values, URL)

    def standalone(self, config: Config, start_s: float) -> ByteDevice:
        """The device served alone, on the analytic plant its options place."""
        seed = int(config.get("seed") or 0)
        return self.build(config, self.analytic_plant(config), config["timing"], start_s, seed)

    def fed(
        self, plant: Any, scene_options: Mapping[str, Any], timing: str, start_s: float, seed: int
    ) -> ByteDevice:
        """The device fed by a world's ``plant``, configured by its scene table."""
        return self.build(self.config(scene_options, SCENE), plant, timing, start_s, seed)


def _typed(option: Option, value: Any) -> Any:
    return (
        option.parse(value)
        if isinstance(value, str) and option.type is not str
        else (option.check(value))
    )


TIMING = Option(
    "timing",
    str,
    "device durations as on the device (reference) or scaled down (fast)",
    default="reference",
    choices=("reference", "fast"),
    scope=STANDALONE,
)
SEED = Option("seed", int, "noise seed (an integer; deterministic)", default=0, scope=STANDALONE)
