"""Multi-fingered hands (the BarrettHand BH8-280)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import Protocol

from graspio.drivers.interfaces.core import Lifecycle

# -- multi-fingered hands (the BarrettHand BH8-280) -------------------------------------------


class HandDigit(IntEnum):
    """A hand's actuated digits in puck order (BarrettHand pucks 11, 12, 13, 14)."""

    F1 = 0
    F2 = 1
    F3 = 2
    SPREAD = 3


FINGERS: tuple[HandDigit, ...] = (HandDigit.F1, HandDigit.F2, HandDigit.F3)
ALL_DIGITS: tuple[HandDigit, ...] = (*FINGERS, HandDigit.SPREAD)


@dataclass(frozen=True, slots=True)
class FingerState:
    """One finger: motor and inner-link encoders, link angles, breakaway, strain gauge."""

    position_count: int
    """Motor encoder P: 4096 counts a motor turn, 125:1 to the inner link (0 open)."""
    position_rad: float
    """The inner-link angle the motor alone implies, rad(P) / 125; position commands aim here."""
    inner_link_count: int | None
    """The inner-link (secondary) encoder JP, 50:1; None when the finger has none."""
    inner_link_rad: float
    """Inner link from the palm: rad(JP) / 50 with the secondary encoder, else rad(P) / 125."""
    outer_link_rad: float
    """Outer link relative to the inner link: inner / 3 until the TorqueSwitch breaks away."""
    broken_away: bool
    """The TorqueSwitch has broken away (the outer link closes on alone); HI clears it."""
    strain_raw: int | None
    """Strain gauge SG, 12-bit (about 2000 unloaded); None when not read or not fitted."""
    strain_centred: int | None
    """SG minus mid-scale 2048 (signed fingertip load; sign and scale per hand)."""


@dataclass(frozen=True, slots=True)
class SpreadState:
    """The spread (finger 1 and 2 rotation about the palm normal)."""

    position_count: int
    position_rad: float
    """rad(P) / 17.5: 0 .. pi."""


@dataclass(frozen=True, slots=True)
class TactilePad:
    """One tactile pad's newest complete frame set (24 cells)."""

    pressures_n_cm2: tuple[float, ...]
    raw: tuple[int, ...]
    """Cell values as sent, 12-bit; value / 256 = N/cm^2."""
    timestamp_s: float
    """When the set's last frame was taken off the bus (host clock)."""
    age_s: float
    """How old the set was when the snapshot was taken (0 if it completed during the update)."""


@dataclass(frozen=True, slots=True)
class Wrench:
    """A force/torque sensor reading, in the sensor's frame."""

    force_n: tuple[float, float, float]
    torque_nm: tuple[float, float, float]
    status: int | None
    """The sensor's saturation byte when sent: bit 6 now saturated, bits 0-5 since the tare."""
    timestamp_s: float

    @property
    def saturated(self) -> bool:
        return self.status is not None and bool(self.status & 0x40)


@dataclass(frozen=True, slots=True)
class HandState:
    """One read of a hand: positions, strain, tactile pads and the wrist F/T sensor."""

    timestamp_s: float
    """When the position (and strain) requests went out; the pucks sample right after."""
    fingers: tuple[FingerState, FingerState, FingerState]
    spread: SpreadState
    tactile: tuple[TactilePad | None, ...]
    """F1, F2, F3 and palm pads; None for a pad that is absent or has no complete set yet."""
    wrench: Wrench | None
    """None when the hand has no F/T sensor or the update did not read it."""

    @property
    def positions_rad(self) -> tuple[float, float, float, float]:
        f1, f2, f3 = self.fingers
        return (f1.position_rad, f2.position_rad, f3.position_rad, self.spread.position_rad)

    @property
    def positions_count(self) -> tuple[int, int, int, int]:
        f1, f2, f3 = self.fingers
        return (f1.position_count, f2.position_count, f3.position_count, self.spread.position_count)

    @property
    def broken_away(self) -> tuple[bool, bool, bool]:
        f1, f2, f3 = self.fingers
        return (f1.broken_away, f2.broken_away, f3.broken_away)


class Hand(Lifecycle, Protocol):
    """A three-fingered hand with a spread: moves in radians, one snapshot per ``update``."""

    @property
    def state(self) -> HandState | None:
        """The last snapshot read (no I/O)."""
        ...

    def update(self) -> HandState:
        """Read positions and sensors (bus traffic) and return the snapshot."""
        ...

    def initialize(self, timeout_s: float | None = None) -> HandState:
        """Re-zero every digit against its open stop (clears breakaway). Moves the hand."""
        ...

    def move_rad(
        self,
        targets: Mapping[HandDigit, float],
        *,
        velocity_rad_s: float | None = None,
        wait: bool = True,
        timeout_s: float | None = None,
    ) -> HandState | None:
        """Move digits to joint angles (rad) on trapezoidal profiles; with ``wait``, bounded."""
        ...

    def set_velocity_rad_s(
        self, velocities: Mapping[HandDigit, float], *, deadline_s: float
    ) -> None:
        """Joint velocities (rad/s, closing positive) for the digits named; returns at once.
        Each holds until the next command for that digit or until ``deadline_s`` seconds from
        now, when the driver stops the digit (holding it where it is): renew before then to
        keep moving. Every value is checked before anything is sent (`CommandRangeError`);
        refused before activation (`NotActiveError`)."""
        ...

    def open_digits(
        self, digits: Sequence[HandDigit] = FINGERS, *, wait: bool = True
    ) -> HandState | None:
        """Open digits fully. (``open`` is the lifecycle step.)"""
        ...

    def close_digits(
        self, digits: Sequence[HandDigit] = FINGERS, *, wait: bool = True
    ) -> HandState | None:
        """Close digits until closed or stopped by an object."""
        ...

    def stop(self, digits: Sequence[HandDigit] = ALL_DIGITS) -> None:
        """Hold digits where they are."""
        ...

    def tare_wrench(self) -> None:
        """Zero the F/T sensor."""
        ...
