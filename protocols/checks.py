"""Checks for every public number that enters a driver or a codec, done before any byte is sent.

A NaN passes ``x <= 0`` and ``x > limit`` alike, so a comparison alone turns a stated bound
into an endless wait and lets a command reach the codec, which then fails with a foreign
exception, sometimes after a status read already went out. Every driver therefore passes its
public numbers (constructor options, command values, timeouts, rates, addresses) through these
functions first, and the codecs use the same functions for their own checks, so a value a driver
did not check still meets one rule and one message. The checks are pure (no I/O), so they live
with the codecs; ``graspio.drivers.checks`` re-exports them for the drivers. The rules, the same
everywhere:

- A boolean is never a number here (``True`` is an ``int`` in Python, but ``speed=True`` is a
  mistake, not 1).
- Where the wire carries an integer (counts, registers, addresses, masks, slave ids, rates in
  whole hertz, baud rates), only integers are accepted: ``int`` and numpy's integer types.
  A float is refused even when it is integral (``100.0``): being strict is the one consistent
  rule, and a float that happens to be integral usually came out of arithmetic that could as
  well have produced ``100.4``. Callers convert with ``round()`` where rounding is what they
  mean (as ``move_mm`` does from millimetres to counts).
- Where the value is physical (seconds, millimetres, newtons, radians), ``int`` and ``float``
  (and numpy's real types) are accepted, and must be finite.
- A timeout is finite, positive and at most `MAX_TIMEOUT_S`: a bound that is not a number of
  seconds a person would wait is no bound.
- Everything else (strings, None where None is not allowed, complex numbers) is refused.

Each refusal is a `CommandRangeError` (a ``ValueError``) naming the parameter, the value as
given (its ``repr``) and the accepted range; the message is built so that it cannot fail itself,
whatever the value is.
"""

from __future__ import annotations

import math
import numbers
import operator
from typing import SupportsFloat, SupportsIndex, cast

from graspio.protocols.errors import CommandRangeError

__all__ = [
    "I2C_ADDRESS_RANGE",
    "MAX_TIMEOUT_S",
    "byte_count",
    "finite_in_range",
    "finite_non_negative",
    "finite_positive",
    "i2c_address",
    "i2c_bus_address",
    "integral_in_range",
    "timeout_s",
    "timeout_s_or_none",
]

MAX_TIMEOUT_S = 86_400.0
"""The longest bound (one day) any driver accepts for a timeout, a period or an interval."""

I2C_ADDRESS_RANGE = (0x08, 0x77)
"""7-bit addresses a device may be given (I2C-bus specification UM10204 §3.1.12): 0x00-0x07
(general call, START byte, CBUS, other buses, Hs-mode masters) and 0x78-0x7F (10-bit
addressing, device ID) are reserved."""


def _shown(value: object) -> str:
    """``repr(value)`` for an error message, never raising (a hostile ``__repr__`` included)."""
    try:
        return repr(value)
    except Exception:  # the message must be built whatever the value is
        return f"<{type(value).__name__}>"


def _refuse(name: str, value: object, wanted: str) -> CommandRangeError:
    return CommandRangeError(f"{name} {_shown(value)} is not {wanted}")


def _is_integer(value: object) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _is_real(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def integral_in_range(name: str, value: object, low: int, high: int) -> int:
    """``value`` as an ``int`` if it is an integer (not a bool, not a float) in low..high."""
    wanted = f"an integer in {low}..{high}"
    if not _is_integer(value):
        raise _refuse(name, value, wanted)
    number = operator.index(cast(SupportsIndex, value))
    if not low <= number <= high:
        raise _refuse(name, value, wanted)
    return number


def finite_in_range(name: str, value: object, low: float, high: float, *, unit: str = "") -> float:
    """``value`` as a ``float`` if it is a finite real number (not a bool) in low..high."""
    suffix = f" {unit}" if unit else ""
    wanted = f"a finite number in {low:g}..{high:g}{suffix}"
    if not _is_real(value):
        raise _refuse(name, value, wanted)
    number = float(cast(SupportsFloat, value))
    if not (math.isfinite(number) and low <= number <= high):
        raise _refuse(name, value, wanted)
    return number


def finite_positive(name: str, value: object, *, unit: str = "", high: float = math.inf) -> float:
    """``value`` as a ``float`` if it is finite, above zero and at most ``high``."""
    suffix = f" {unit}" if unit else ""
    top = "" if math.isinf(high) else f" and at most {high:g}{suffix}"
    wanted = f"a finite number above 0{suffix}{top}"
    if not _is_real(value):
        raise _refuse(name, value, wanted)
    number = float(cast(SupportsFloat, value))
    if not (math.isfinite(number) and 0.0 < number <= high):
        raise _refuse(name, value, wanted)
    return number


def finite_non_negative(
    name: str, value: object, *, unit: str = "s", high: float = MAX_TIMEOUT_S
) -> float:
    """``value`` as a ``float`` if it is finite and in 0..``high`` (a wait that may be zero)."""
    return finite_in_range(name, value, 0.0, high, unit=unit)


def timeout_s(name: str, value: object) -> float:
    """A bound in seconds: finite, above zero, at most `MAX_TIMEOUT_S`."""
    return finite_positive(name, value, unit="s", high=MAX_TIMEOUT_S)


def timeout_s_or_none(name: str, value: object) -> float | None:
    """`timeout_s`, with None passed through (the caller's default applies)."""
    return None if value is None else timeout_s(name, value)


def i2c_address(name: str, value: object) -> int:
    """A 7-bit address a device may answer at (`I2C_ADDRESS_RANGE`, reserved ones refused)."""
    low, high = I2C_ADDRESS_RANGE
    if not _is_integer(value):
        raise _refuse(name, value, f"an integer 7-bit address in {low:#04x}..{high:#04x}")
    number = operator.index(cast(SupportsIndex, value))
    if not low <= number <= high:
        raise CommandRangeError(
            f"{name} {_shown(value)} is not an I2C address a device may take: "
            f"{low:#04x}..{high:#04x} (0x00-0x07 and 0x78-0x7F are reserved; 0x00 is the "
            "general call)"
        )
    return number


def i2c_bus_address(value: object) -> int:
    """Any 7-bit address an I2C bridge can put on the bus (0x00..0x7F: a bridge is a tool,
    so the reserved ones are the caller's to use; a device's own address uses `i2c_address`)."""
    return integral_in_range("I2C address", value, 0x00, 0x7F)


def byte_count(value: object, high: int) -> int:
    """How many bytes to read in one transfer: an integer in 1..``high``."""
    return integral_in_range("byte count", value, 1, high)
