"""argparse ``type=`` functions and checks shared by every ``graspio`` command.

Each raises `argparse.ArgumentTypeError`, so a bad value ends as argparse's one-line usage error
and exit 2, before any work starts. Nothing here imports more than the standard library, so the
parsers that use it stay quick to build (``--help`` and usage errors answer at once).
"""

from __future__ import annotations

import argparse
import math
import os
import re
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path

MODBUS_SLAVE_IDS = range(1, 248)
"""Modbus RTU unicast addresses: 0 is broadcast, 248..255 are reserved."""
MAX_BAUD = 12_000_000
"""The fastest UART rate any USB serial adapter graspio knows offers (FT232H: 12 Mbaud)."""


def integer(text: str) -> int:
    """Any integer, in decimal (a seed, say); ``1.5`` and ``x`` are refused."""
    try:
        return int(text, 10)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None


def int_in(low: int, high: int | None = None, what: str = "value") -> Callable[[str], int]:
    """An integer in ``low..high`` (no upper bound when ``high`` is None)."""

    def parse(text: str) -> int:
        value = integer(text)
        if value < low or (high is not None and value > high):
            bound = f"at least {low}" if high is None else f"in {low}..{high}"
            raise argparse.ArgumentTypeError(f"{what} {value} must be {bound}")
        return value

    parse.__name__ = what  # argparse names the type in its messages
    return parse


positive_int = int_in(1, what="count")


def real(text: str) -> float:
    """A finite number (``nan`` and ``inf`` are refused: no device measures them)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def float_in(
    low: float, high: float | None = None, what: str = "value", *, open_low: bool = False
) -> Callable[[str], float]:
    """A finite number >= ``low`` (> ``low`` when ``open_low``) and <= ``high`` if given."""

    def parse(text: str) -> float:
        value = real(text)
        if value < low or (open_low and value == low) or (high is not None and value > high):
            sign = ">" if open_low else ">="
            bound = f"{sign} {low:g}" + ("" if high is None else f" and <= {high:g}")
            raise argparse.ArgumentTypeError(f"{what} {value:g} must be {bound}")
        return value

    parse.__name__ = what
    return parse


positive_seconds = float_in(0.0, what="duration (s)", open_low=True)
distance_mm = float_in(0.0, what="distance (mm)")
pressure_kpa = float_in(0.0, what="pressure (kPa)")
baud = int_in(1, MAX_BAUD, what="baud rate")
slave_id = int_in(MODBUS_SLAVE_IDS.start, MODBUS_SLAVE_IDS.stop - 1, what="slave id")


def writable_folder(path: Path) -> Path:
    """Make ``path`` (and its parents) and write and remove a probe file in it, so a report that
    cannot be written is refused before the work that would fill it, not after."""
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{path} is in the way: it exists and is not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".graspio-probe-", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise argparse.ArgumentTypeError(
            f"cannot write a report in {path}: {err.strerror or err}"
        ) from None
    return path


def report_folder(text: str) -> Path:
    """``--report DIR``: a folder graspio can write in (made if missing)."""
    return writable_folder(Path(text))


def _name_key(text: str) -> str:
    """The spelling-free key of a name: case, degree and percent signs, the word ``beta``
    (or ``b``) for ``β`` and runs of spaces do not count (``'Y beta 10'`` == ``'y β 10'``)."""
    key = text.strip().lower().replace("°", " ").replace("%", " ")
    key = re.sub(r"(?<=[a-zβ])(?=\d)|(?<=\d)(?=[a-zβ])", " ", key)  # 'beta10' -> 'beta 10'
    key = re.sub(r"\b(deg|degrees|percent)\b", " ", key)
    key = re.sub(r"\b(beta|b)\b", "β", key)
    return " ".join(key.split())


def choice_of(names: Iterable[str], what: str) -> Callable[[str], str]:
    """One of ``names``, in any spelling `_name_key` equates; the canonical name is returned
    and a name that does not exist is refused with the list of those that do."""
    canonical = {_name_key(name): name for name in names}

    def parse(text: str) -> str:
        found = canonical.get(_name_key(text))
        if found is None:
            known = ", ".join(repr(name) for name in canonical.values())
            raise argparse.ArgumentTypeError(f"unknown {what} {text!r}; known: {known}")
        return found

    parse.__name__ = what
    return parse


def from_parser(parse: Callable[[str], object], what: str) -> Callable[[str], object]:
    """An argparse ``type`` from a parser raising ValueError (a device registry option's
    ``parse``): its message becomes argparse's, so the words are the parser's own."""

    def convert(text: str) -> object:
        try:
            return parse(text)
        except ValueError as err:
            raise argparse.ArgumentTypeError(str(err)) from None

    convert.__name__ = what
    return convert
