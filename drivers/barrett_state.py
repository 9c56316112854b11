"""BarrettHand BH8-280 units: encoder counts to link angles, breakaway, strain, F/T scaling.

Numbers from barrett-can.md §4 (BH8 manual Table 10, libbarrett ``hand.h``/``Hand::update``):
4096 counts a motor turn; finger motor 125:1 to the inner link, inner-link encoder 50:1, outer
link 375:1; spread 17.5:1. Fingers 0 .. 140 degrees = 0 .. 199,111 motor counts, spread
0 .. 180 degrees = 0 .. 35,840 counts. With the inner-link encoder (libbarrett):
``inner = rad(JP) / 50``, ``outer = rad(P) (1/125 + 1/375) - inner``; without it
``inner = rad(P) / 125``, ``outer = inner / 3`` (true only until breakaway). Breakaway as owd
flags it: ``P - 2.5 JP > 9,500`` counts (about 5 % of the range).
"""

from __future__ import annotations

import math

from graspio.drivers import checks
from graspio.drivers.interfaces import FingerState, HandDigit, SpreadState, Wrench
from graspio.protocols.barrett_puck import FORCE_SCALE, TORQUE_SCALE

COUNTS_PER_REV = 4096
RAD_PER_COUNT = 2.0 * math.pi / COUNTS_PER_REV
FINGER_RATIO = 125.0
INNER_ENCODER_RATIO = 50.0
OUTER_RATIO = 375.0
SPREAD_RATIO = 17.5

FINGER_MAX_RAD = math.radians(140.0)
SPREAD_MAX_RAD = math.pi
FINGER_MAX_COUNT = round(FINGER_MAX_RAD * FINGER_RATIO / RAD_PER_COUNT)  # 199,111
SPREAD_MAX_COUNT = round(SPREAD_MAX_RAD * SPREAD_RATIO / RAD_PER_COUNT)  # 35,840

BREAKAWAY_COUNTS = 9_500
STRAIN_CENTRE = 2048

MAX_VELOCITY_COUNTS_MS = 500
"""graspio's bound on MV and |V| (counts per ms): 2.5 times the fingers' default of 200."""
MAX_TORQUE = 3300
"""Peak MT the BHand API allows fingers and spread ("may overheat and damage motors" above)."""
DEFAULT_TORQUE = 2200
"""owd's initial hand torque (sustained 1100): the cap written at configure."""

_FINGER_RAD = RAD_PER_COUNT / FINGER_RATIO
_INNER_RAD = RAD_PER_COUNT / INNER_ENCODER_RATIO
_MOTOR_TO_OUTER_PLUS_INNER = RAD_PER_COUNT * (1.0 / FINGER_RATIO + 1.0 / OUTER_RATIO)
_SPREAD_RAD = RAD_PER_COUNT / SPREAD_RATIO
_INNER_PER_MOTOR = FINGER_RATIO / INNER_ENCODER_RATIO  # 2.5 motor counts a JP count


def max_count(digit: HandDigit) -> int:
    return SPREAD_MAX_COUNT if digit is HandDigit.SPREAD else FINGER_MAX_COUNT


def count_to_rad(digit: HandDigit, count: float) -> float:
    """Joint angle of a motor count: inner link for a finger, spread angle for the spread."""
    return count * (_SPREAD_RAD if digit is HandDigit.SPREAD else _FINGER_RAD)


def rad_to_count(digit: HandDigit, rad: object) -> int:
    """The motor count of a joint angle (rounded), checked finite and in range."""
    top = SPREAD_MAX_RAD if digit is HandDigit.SPREAD else FINGER_MAX_RAD
    angle = checks.finite_in_range(f"{digit.name} target", rad, -1e-9, top + 1e-9, unit="rad")
    return check_count(digit, round(max(angle, 0.0) / count_to_rad(digit, 1.0)))


def check_count(digit: HandDigit, count: object) -> int:
    """A target in motor counts: an integer in 0..the digit's full travel."""
    return checks.integral_in_range(f"{digit.name} target (counts)", count, 0, max_count(digit))


def velocity_to_counts_ms(digit: HandDigit, rad_s: object, *, signed: bool = False) -> int:
    """A joint speed in rad/s as the pucks' counts per millisecond (MV, or V when signed)."""
    top = MAX_VELOCITY_COUNTS_MS * 1000.0 * count_to_rad(digit, 1.0)
    low = -top if signed else 0.0
    speed = checks.finite_in_range(f"{digit.name} velocity", rad_s, low, top, unit="rad/s")
    return check_velocity(digit, round(speed / count_to_rad(digit, 1.0) / 1000.0), signed=signed)


def check_velocity(digit: HandDigit, counts_ms: object, *, signed: bool = False) -> int:
    """MV (1..500 counts/ms: MV 0 would mean no limit) or, ``signed``, V (-500..500)."""
    low = -MAX_VELOCITY_COUNTS_MS if signed else 1
    name = f"{digit.name} velocity (counts/ms)"
    return checks.integral_in_range(name, counts_ms, low, MAX_VELOCITY_COUNTS_MS)


def check_torque(torque: object) -> int:
    return checks.integral_in_range("torque limit MT", torque, 0, MAX_TORQUE)


def finger_state(p: int, jp: int | None, sg: int | None, threshold: int) -> FingerState:
    """One finger from its position reply (P, JP or None) and strain gauge (None: not read)."""
    motor_rad = p * _FINGER_RAD
    if jp is None:
        inner, outer, broken = motor_rad, motor_rad / 3.0, False
    else:
        inner = jp * _INNER_RAD
        outer = p * _MOTOR_TO_OUTER_PLUS_INNER - inner
        broken = p - _INNER_PER_MOTOR * jp > threshold
    return FingerState(
        position_count=p,
        position_rad=motor_rad,
        inner_link_count=jp,
        inner_link_rad=inner,
        outer_link_rad=outer,
        broken_away=broken,
        strain_raw=sg,
        strain_centred=None if sg is None else sg - STRAIN_CENTRE,
    )


def spread_state(p: int) -> SpreadState:
    return SpreadState(position_count=p, position_rad=p * _SPREAD_RAD)


def wrench(
    force_raw: tuple[int, int, int],
    torque_raw: tuple[int, int, int],
    status: int | None,
    timestamp_s: float,
) -> Wrench:
    """F/T raw values: force / 256 N, torque / 4096 N m (§6)."""
    fx, fy, fz = force_raw
    tx, ty, tz = torque_raw
    return Wrench(
        force_n=(fx / FORCE_SCALE, fy / FORCE_SCALE, fz / FORCE_SCALE),
        torque_nm=(tx / TORQUE_SCALE, ty / TORQUE_SCALE, tz / TORQUE_SCALE),
        status=status,
        timestamp_s=timestamp_s,
    )
