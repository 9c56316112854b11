"""Motion on the BarrettHand's motor pucks: MODE, the limits, HI and the "done" test
(barrett-can.md §3.3-§3.5, §8.10; WIKI ControlModes; libbarrett ``Hand``).

- Trapezoidal (MODE 5): SET E per puck, then SET MODE 5 (one group frame for the whole hand).
  The move ends by itself: MODE falls to 3 (HOLD != 0) or 0 (HOLD 0), also when an object stalls
  it for TSTOP ms, so TSTOP must be > 0 (pyHand: 50 fingers, 150 spread).
- Position (MODE 3): the puck holds what it was entered at; a trapezoidal move with HOLD 1 ends
  in MODE 3 holding its target. SET P is never sent: it redefines the encoder's zero (§4).
- Velocity (MODE 4): V counts/ms, clamped by the puck to MV; TSTOP 0 for streaming. Each
  digit's velocity holds until its deadline (host clock); the pucks have no velocity watchdog
  (WIKI ControlModes: velocity mode has "no minimum rate"), so the driver enforces it: every
  command and read first holds (MODE 3) each digit whose deadline has passed (`expire`).
- HI: fingers first, then the spread; MODE reads 5 while it runs and only GET MODE is sent
  meanwhile (OWD); done as a move is, after having been seen busy (libbarrett ``initialize``).

Limits (MV, MT), HOLD and TSTOP are cached per digit so a command sends only what changes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TypeVar

from graspio.drivers import barrett_state as units
from graspio.drivers import checks
from graspio.drivers.barrett_bus import PuckLink, property_reply_id
from graspio.drivers.barrett_reader import HAND_GROUP_ID, requests_for
from graspio.drivers.errors import CommandRangeError, DeviceTimeoutError
from graspio.drivers.interfaces import ALL_DIGITS, FINGERS, HandDigit
from graspio.protocols.barrett_properties import Cmd, Mode, PropertyTable
from graspio.protocols.barrett_puck import HAND_IDS

__all__ = [
    "DEFAULT_VELOCITY_DEADLINE_S",
    "MAX_DEADLINE_S",
    "MOVE_TSTOP",
    "PUCKS",
    "DigitCommander",
    "by_digit",
    "check_deadline",
    "digit",
    "digits_in_order",
    "velocity_counts",
    "velocity_rad_s",
]

_T = TypeVar("_T")

PUCKS: Mapping[HandDigit, int] = dict(zip(ALL_DIGITS, HAND_IDS, strict=True))
MOVE_TSTOP: Mapping[HandDigit, int] = {
    HandDigit.F1: 50,
    HandDigit.F2: 50,
    HandDigit.F3: 50,
    HandDigit.SPREAD: 150,
}
"""TSTOP (ms) for self-ending moves on a puck configured with 0 (pyHand's values)."""
DEFAULT_VELOCITY_DEADLINE_S = 1.0
"""How long a velocity command holds when its caller names no deadline."""
MAX_DEADLINE_S = 60.0
"""The longest a velocity command may hold without renewal."""


class DigitCommander:
    """SETs and MODE polls for the four motor pucks, with per-digit caches."""

    def __init__(
        self,
        link: PuckLink,
        table: PropertyTable,
        *,
        group_ok: bool,
        reply_timeout_s: float,
        poll_interval_s: float,
    ) -> None:
        self._link = link
        self._clock = link.clock
        self.table = table
        self.group_ok = group_ok
        self.reply_timeout_s = reply_timeout_s
        self.poll_interval_s = poll_interval_s
        self.hold: dict[HandDigit, int] = dict.fromkeys(ALL_DIGITS, 0)
        self.tstop: dict[HandDigit, int] = dict.fromkeys(ALL_DIGITS, 0)
        self.move_tstop: dict[HandDigit, int] = dict(MOVE_TSTOP)
        """TSTOP restored for self-ending moves after streaming set it to 0."""
        self.mv: dict[HandDigit, int] = dict.fromkeys(ALL_DIGITS, 0)
        self.mt: dict[HandDigit, int] = dict.fromkeys(ALL_DIGITS, 0)
        self.mode: dict[HandDigit, int | None] = dict.fromkeys(ALL_DIGITS, None)
        """Last MODE commanded or read (None: unknown)."""
        self.velocity_until: dict[HandDigit, float] = {}
        """Host-clock deadline of each digit's velocity command (only digits in MODE 4)."""

    # -- frames ------------------------------------------------------------------------------

    def set(self, digit: HandDigit, name: str, value: int) -> None:
        table = self.table
        self._link.send_set(PUCKS[digit], table.id(name), value, wide=table.is_wide(name))

    def set_cached(self, digits: Sequence[HandDigit], name: str, value: int) -> None:
        """SET ``name`` where the cache says it differs (MV, MT, HOLD, TSTOP)."""
        cache = {"MV": self.mv, "MT": self.mt, "HOLD": self.hold, "TSTOP": self.tstop}[name]
        for digit in digits:
            if cache[digit] != value:
                self.set(digit, name, value)
                cache[digit] = value

    def set_modes(self, digits: Sequence[HandDigit], mode: int) -> None:
        if self.group_ok and tuple(digits) == ALL_DIGITS:
            self._link.send_set(HAND_GROUP_ID, self.table.id("MODE"), mode, wide=False)
        else:
            for digit in digits:
                self.set(digit, "MODE", mode)
        for digit in digits:
            self.mode[digit] = mode
            if mode != Mode.VELOCITY:
                self.velocity_until.pop(digit, None)

    # -- motion ------------------------------------------------------------------------------

    def trapezoidal(
        self,
        counts: Mapping[HandDigit, int],
        velocity: Mapping[HandDigit, int] | None,
        torque: int | None,
        hold: bool | None,
    ) -> None:
        """E and MODE 5 for every digit of ``counts`` (limits first)."""
        digits = [d for d in ALL_DIGITS if d in counts]
        self._prepare(digits, velocity, torque, hold, streaming=False)
        for digit in digits:
            self.set(digit, "E", counts[digit])
        self.set_modes(digits, Mode.TRAPEZOIDAL)

    def command(
        self,
        digits: Sequence[HandDigit],
        cmd: Cmd,
        velocity: Mapping[HandDigit, int] | None,
        torque: int | None,
    ) -> None:
        """CMD C / O (a trapezoidal move to CT / OT that ends on a stall after TSTOP)."""
        self._prepare(digits, velocity, torque, None, streaming=False)
        for digit in digits:
            self.set(digit, "CMD", cmd)
            self.mode[digit] = Mode.TRAPEZOIDAL
            self.velocity_until.pop(digit, None)

    def velocity(
        self,
        velocities: Mapping[HandDigit, int],
        limit: Mapping[HandDigit, int] | None,
        torque: int | None,
        deadline_s: float,
    ) -> None:
        """V (counts/ms, signed) and MODE 4 where not in it already, each digit held for
        ``deadline_s`` from now unless renewed (`expire`)."""
        digits = [d for d in ALL_DIGITS if d in velocities]
        self._prepare(digits, limit, torque, None, streaming=True)
        for digit in digits:
            self.set(digit, "V", velocities[digit])
        entering = [d for d in digits if self.mode[d] != Mode.VELOCITY]
        if entering:
            self.set_modes(entering, Mode.VELOCITY)
        until = self._clock.now() + deadline_s
        for digit in digits:
            self.velocity_until[digit] = until

    def expire(self) -> tuple[HandDigit, ...]:
        """Hold (MODE 3) every digit whose velocity deadline has passed; returns them."""
        if not self.velocity_until:
            return ()
        now = self._clock.now()
        lapsed = tuple(d for d in ALL_DIGITS if self.velocity_until.get(d, now + 1.0) <= now)
        if lapsed:
            self.set_modes(lapsed, Mode.PID)
        return lapsed

    def _prepare(
        self,
        digits: Sequence[HandDigit],
        velocity: Mapping[HandDigit, int] | None,
        torque: int | None,
        hold: bool | None,
        *,
        streaming: bool,
    ) -> None:
        for digit in digits:
            if velocity is not None and digit in velocity:
                self.set_cached((digit,), "MV", velocity[digit])
            if torque is not None:
                self.set_cached((digit,), "MT", torque)
            if hold is not None:
                self.set_cached((digit,), "HOLD", int(hold))
            if streaming:
                self.set_cached((digit,), "TSTOP", 0)
            elif self.tstop[digit] <= 0:
                self.set_cached((digit,), "TSTOP", self.move_tstop[digit])

    # -- waiting -----------------------------------------------------------------------------

    def read_modes(self, digits: Sequence[HandDigit]) -> dict[HandDigit, int]:
        """GET MODE of ``digits`` (one group frame for the whole hand), bounded."""
        link, prop = self._link, self.table.id("MODE")
        pucks = [PUCKS[d] for d in digits]
        queues = [link.expect(property_reply_id(p)) for p in pucks]
        link.drain()
        link.clear(queues)
        for msg in requests_for(prop, pucks, HAND_IDS, self.group_ok):
            link.send(msg)
        deadline = self._clock.now() + self.reply_timeout_s
        modes: dict[HandDigit, int] = {}
        for digit, puck, queue in zip(digits, pucks, queues, strict=True):
            value = link.take_property(queue, puck, prop, "MODE", deadline)
            if value is None:
                raise DeviceTimeoutError(
                    f"puck {puck} did not answer GET MODE within "
                    f"{self.reply_timeout_s * 1e3:.3g} ms on CAN bus {link.name}"
                )
            modes[digit] = self.mode[digit] = value
            if value != Mode.VELOCITY:
                self.velocity_until.pop(digit, None)
        return modes

    def done(self, digit: HandDigit, mode: int) -> bool:
        """libbarrett ``doneMoving``: MODE 0, or MODE 3 on a puck that holds (HOLD != 0)."""
        return mode == Mode.IDLE or (mode == Mode.PID and self.hold[digit] != 0)

    def wait_done(
        self,
        digits: Sequence[HandDigit],
        timeout_s: float,
        what: str,
        *,
        busy_first: bool = False,
    ) -> dict[HandDigit, int]:
        """Poll MODE every ``poll_interval_s`` until every digit is `done`, at most
        ``timeout_s``. With ``busy_first`` a digit counts only once it was seen busy."""
        clock = self._clock
        deadline = clock.now() + timeout_s
        seen_busy: set[HandDigit] = set()
        while True:
            modes = self.read_modes(digits)
            finished = True
            for digit, mode in modes.items():
                if not self.done(digit, mode):
                    seen_busy.add(digit)
                    finished = False
                elif busy_first and digit not in seen_busy:
                    finished = False
            if finished:
                return modes
            self.expire()  # a velocity on another digit may lapse while this one moves
            now = clock.now()
            if now >= deadline:
                listed = ", ".join(f"{d.name} MODE {m}" for d, m in modes.items())
                raise DeviceTimeoutError(
                    f"the hand did not {what} within {timeout_s:.3g} s ({listed})"
                )
            self._link.pump_until(min(deadline, now + self.poll_interval_s))

    def initialize(self, timeout_s: float) -> None:
        """HI on the fingers, waited for; then on the spread (each within ``timeout_s``)."""
        for digits in (FINGERS, (HandDigit.SPREAD,)):
            for digit in digits:
                self.set(digit, "CMD", Cmd.HI)
                self.mode[digit] = Mode.TRAPEZOIDAL
                self.velocity_until.pop(digit, None)
            names = "/".join(d.name for d in digits)
            self.wait_done(digits, timeout_s, f"finish HI on {names}", busy_first=True)

    def move_bound_s(
        self, digits: Sequence[HandDigit], full_counts: Mapping[HandDigit, int]
    ) -> float:
        """A bound for a move of ``digits``: full travel at MV (the puck's free speed when MV is 0),
        twice over, plus TSTOP and a second."""
        worst = 0.0
        for digit in digits:
            mv = self.mv[digit] if self.mv[digit] > 0 else 400
            worst = max(worst, 2.0 * full_counts[digit] / mv / 1000.0 + self.tstop[digit] / 1000.0)
        return worst + 1.0


def check_deadline(deadline_s: object) -> float:
    """A velocity's hold time: finite, above 0, at most `MAX_DEADLINE_S`."""
    return checks.finite_positive("deadline_s", deadline_s, unit="s", high=MAX_DEADLINE_S)


def velocity_counts(
    velocities: Mapping[HandDigit, int], limit: int | None, deadline_s: float
) -> tuple[dict[HandDigit, int], dict[HandDigit, int] | None, float]:
    """V per digit (signed counts/ms), MV (``limit``) for those digits and the deadline,
    all checked (before any frame)."""
    v = {d: units.check_velocity(d, x, signed=True) for d, x in by_digit(velocities).items()}
    mv = None if limit is None else {d: units.check_velocity(d, limit) for d in v}
    return v, mv, check_deadline(deadline_s)


def velocity_rad_s(
    velocities: Mapping[HandDigit, float], limit_rad_s: float | None, deadline_s: float
) -> tuple[dict[HandDigit, int], dict[HandDigit, int] | None, float]:
    """`velocity_counts` from joint speeds (and the limit) in rad/s."""
    targets = by_digit(velocities)
    v = {d: units.velocity_to_counts_ms(d, x, signed=True) for d, x in targets.items()}
    mv = None
    if limit_rad_s is not None:
        mv = {d: units.velocity_to_counts_ms(d, limit_rad_s) for d in v}
    return v, mv, check_deadline(deadline_s)


def digit(value: object) -> HandDigit:
    """``value`` (a digit, its index 0..3 or its name) as a digit; `CommandRangeError` if none."""
    if isinstance(value, HandDigit):
        return value
    try:
        if isinstance(value, int) and not isinstance(value, bool):
            return HandDigit(value)
        if isinstance(value, str):
            return HandDigit[value]
    except (KeyError, ValueError):
        pass
    raise CommandRangeError(f"{value!r} is not a hand digit (F1, F2, F3, SPREAD)")


def digits_in_order(digits: Sequence[object]) -> tuple[HandDigit, ...]:
    """Digits in puck order, each once; `CommandRangeError` for none or an unknown one."""
    chosen = {digit(d) for d in digits}
    if not chosen:
        raise CommandRangeError("no digits named")
    return tuple(d for d in ALL_DIGITS if d in chosen)


def by_digit(targets: Mapping[HandDigit, _T]) -> dict[HandDigit, _T]:
    """``targets`` keyed by digit in puck order; `CommandRangeError` for none or an unknown."""
    keyed = {digit(d): value for d, value in targets.items()}
    if not keyed:
        raise CommandRangeError("no digits named")
    return {d: keyed[d] for d in ALL_DIGITS if d in keyed}
