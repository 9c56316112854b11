"""Hostile values for the hostile-number tests (tests/drivers/test_hostile_numbers.py), the
row type of their table (tests/support/hostile_rows.py) and the None rule.

The hostile values are NaN, infinities, fractions, huge, negative, booleans, strings, and (where
the wire is integral) integral floats such as 100.0, which `graspio.drivers.checks` refuses by
rule. None is hostile too wherever the parameter's type hint does not allow it
(`none_is_a_default`): there a None must be refused, not read as "use the default".
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any

from graspio.drivers.barrett_hand import BarrettHand
from graspio.drivers.barrett_setup import HandSettings
from graspio.drivers.i2c_buspirate import BusPirateI2C
from graspio.drivers.i2c_usbiss import UsbIssI2C
from graspio.drivers.modbus_client import ModbusRtuClient
from graspio.drivers.proximity_board import ProximityBoard
from graspio.drivers.remodel import RemodelProximityFinger, RemodelTactileFinger
from graspio.drivers.robotiq import RobotiqGripper
from graspio.drivers.tactile_pads import TactilePads
from graspio.drivers.vl6180x import VL6180X, bring_up_sensors
from hypothesis import strategies as st

NOT_NUMBERS: list[object] = [True, False, "1", b"\x01", 1j, [1]]  # None: see none_is_a_default
NON_FINITE = [math.nan, math.inf, -math.inf]
HUGE = [1e300, -1e300, 10**30, -(10**30)]


def hostile_reals() -> st.SearchStrategy[object]:
    """For physical values (s, mm, N, rad): never finite-and-in-range."""
    return st.one_of(st.sampled_from(NOT_NUMBERS + NON_FINITE + HUGE), st.floats(max_value=-1e-6))


def hostile_ints() -> st.SearchStrategy[object]:
    """For values the wire carries as integers: also fractions and integral floats."""
    return st.one_of(
        hostile_reals(),
        st.floats(-1e6, 1e6).filter(lambda x: not x.is_integer()),
        st.integers(-1000, 1000).map(float),  # 100.0: refused by rule (checks.py)
        st.integers(max_value=-1),
        st.integers(min_value=2**32),
    )


def hostile_timeouts() -> st.SearchStrategy[object]:
    return st.one_of(hostile_reals(), st.just(0.0), st.just(0), st.floats(1e6, 1e300))


@dataclass(frozen=True)
class Row:
    driver: str
    call: str
    kind: str  # a key of STRATEGY
    run: Callable[[Any, object], object]

    @property
    def id(self) -> str:
        return f"{self.driver}:{self.call}"


def _signed(strategy: st.SearchStrategy[object], top: float) -> st.SearchStrategy[object]:
    """For signed values (V counts/ms, rad/s): a negative number within range is valid."""

    def valid(value: object) -> bool:
        number = isinstance(value, int | float) and not isinstance(value, bool)
        return number and -top <= value <= 0  # type: ignore[operator]

    return strategy.filter(lambda value: not valid(value))


STRATEGY = {
    "int": hostile_ints,
    "real": hostile_reals,
    "timeout": hostile_timeouts,
    "signed-int": lambda: _signed(hostile_ints(), 500),
    "signed-real": lambda: _signed(hostile_reals(), 1e3),
}


DRIVER_CLASSES: dict[str, type[Any]] = {
    "robotiq": RobotiqGripper,
    "barrett": BarrettHand,
    "proximity": ProximityBoard,
    "tactile-pads": TactilePads,
    "remodel-tactile": RemodelTactileFinger,
    "remodel-proximity": RemodelProximityFinger,
    "vl6180x": VL6180X,
    "buspirate": BusPirateI2C,
    "usb-iss": UsbIssI2C,
}
_HAND_SETTINGS = {field.name for field in fields(HandSettings)}
_FUNCTIONS: dict[str, Callable[..., object]] = {
    "bring_up_sensors": bring_up_sensors,
    "ModbusRtuClient": ModbusRtuClient.__init__,
}


def target_of(row: Row) -> tuple[Callable[..., object], str]:
    """The function a row calls and the parameter it feeds, from ``row.call``."""
    name, _, rest = row.call.partition("(")
    parameter = rest.rstrip(")")
    if name in _FUNCTIONS:
        return _FUNCTIONS[name], parameter
    owner: type[Any] = DRIVER_CLASSES[row.driver]
    if name.startswith("client."):
        owner, name = ModbusRtuClient, name.removeprefix("client.")
    if owner is BarrettHand and name == "__init__" and parameter in _HAND_SETTINGS:
        return HandSettings, parameter  # passed through ``**settings``
    return getattr(owner, name), parameter


def none_is_a_default(row: Row) -> bool:
    """Whether None is a documented value of the row's parameter: its type hint says so
    (``float | None``, meaning "the default"). A parameter that is not in the signature is a
    value inside a mapping or tuple (a digit's count, a register value), where None is never
    a default."""
    function, parameter = target_of(row)
    found = inspect.signature(function).parameters.get(parameter)
    return found is not None and "None" in str(found.annotation)
