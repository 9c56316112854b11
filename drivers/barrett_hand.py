"""The BarrettHand BH8-280 (pucks 11-14, optional F/T sensor on node 8) on a python-can bus.

Lifecycle (ARCHITECTURE.md): ``open`` finds the pucks and takes a census (STAT, VERS, ROLE, SN),
refusing a hand that is not whole or mixes firmware; nothing is set. ``configure`` wakes
sleeping pucks (libbarrett's order and spacing), picks the firmware's property table, caps MT
and starts the tactile pads (`barrett_setup`); nothing moves. ``activate`` runs HI (fingers,
then spread) when the pucks were just woken, or when asked; only then are motion commands
accepted. ``deactivate`` holds the digits where they are; ``close`` idles the motors (MODE 0) and
lets go of the bus (shutting it down only with ``owns_bus``).

Motion (`barrett_motion`): trapezoidal moves to E (MODE 5) with MV and MT, ending in position
mode (MODE 3) with ``hold=True``; velocity (MODE 4, V) until a deadline; CMD C / O; in radians
(a finger's inner-link angle, the spread angle) or motor counts. Every command is range-checked
before its first frame (`CommandRangeError`) and refused before activation (`NotActiveError`).
``update`` is `barrett_reader`'s one-pass read.
"""

from __future__ import annotations

import contextlib
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Unpack

import can
from graspio.drivers import barrett_motion as motion
from graspio.drivers import barrett_state as units
from graspio.drivers import checks
from graspio.drivers.barrett_bus import BusStats, PuckLink, shut_down
from graspio.drivers.barrett_census import (
    HandCensusError,
    PuckInfo,
    census,
    check_hand,
    discover,
    wake,
)
from graspio.drivers.barrett_motion import DigitCommander, by_digit, digits_in_order
from graspio.drivers.barrett_reader import HandReader
from graspio.drivers.barrett_setup import HandOptions, HandSettings, idle_all, set_up
from graspio.drivers.clock import REAL_CLOCK
from graspio.drivers.errors import GraspioError, LifecycleError, NotActiveError
from graspio.drivers.interfaces import (
    ALL_DIGITS,
    FINGERS,
    Clock,
    HandDigit,
    HandState,
    LifecycleState,
)
from graspio.drivers.lifecycle import LifecycleMachine
from graspio.protocols.barrett_properties import FT_TABLE, Cmd, Mode
from graspio.protocols.barrett_puck import FT_ID, HAND_IDS

__all__ = ["BarrettHand", "HandCensusError", "HandOptions", "HandSettings", "PuckInfo"]

_FULL = {d: units.max_count(d) for d in ALL_DIGITS}


class BarrettHand:
    """A BarrettHand on ``bus`` (any ``can.BusABC``: socketcan, slcan, the in-process bus)."""

    def __init__(
        self,
        bus: can.BusABC,
        *,
        clock: Clock | None = None,
        ft: bool | None = None,
        owns_bus: bool = False,
        queue_len: int = 16,
        name: str = "barrett",
        **settings: Unpack[HandOptions],
    ) -> None:
        """``ft``: None uses the F/T sensor if it answers, True requires it, False ignores it.
        ``settings``: `HandSettings` fields (its timeouts, ``tactile``, ``torque_limit``: the MT
        cap, default 2200, ``breakaway_counts``), checked here before anything is sent."""
        self.settings: HandSettings = replace(HandSettings(), **settings)
        self._clock: Clock = clock or REAL_CLOCK
        self._link = PuckLink(bus, self._clock, queue_len=queue_len, name=name)
        self._owns_bus = owns_bus
        self._ft_wanted = ft
        self._life = LifecycleMachine(f"the hand on {name!r}")
        self._pucks: dict[int, PuckInfo] = {}
        self._ft_stat: int | None = None
        self._motors: DigitCommander | None = None
        self._reader: HandReader | None = None
        self._woken = False
        self._last: HandState | None = None

    # -- lifecycle ---------------------------------------------------------------------------

    @property
    def lifecycle_state(self) -> LifecycleState:
        return self._life.state

    def open(self) -> None:
        """Find the pucks and take the census; `HandCensusError` if this is no whole hand."""
        if not self._life.is_(LifecycleState.CLOSED):
            return
        ids = (*HAND_IDS, FT_ID) if self._ft_wanted is not False else HAND_IDS
        stats = discover(self._link, ids, self.settings.discovery_timeout_s)
        self._ft_stat = stats.pop(FT_ID, None)
        if self._ft_wanted and self._ft_stat is None:
            raise HandCensusError(f"the F/T sensor (node {FT_ID}) did not answer GET STAT")
        pucks = census(self._link, stats, self.settings.reply_timeout_s)
        check_hand(pucks)
        self._pucks = pucks
        self._life.advance(LifecycleState.OPEN)

    def configure(self) -> None:
        """Wake the pucks if they sleep, choose the firmware's table, cap MT, start the pads."""
        if self._life.is_(LifecycleState.CONFIGURED):
            return
        self._life.check_advance(LifecycleState.CONFIGURED)
        s, link = self.settings, self._link
        asleep = [p for p in HAND_IDS if not self._pucks[p].awake]
        asleep += [FT_ID] if self._ft_stat == 0 else []
        if asleep:
            wake(
                link,
                asleep,
                spacing_s=s.wake_spacing_s,
                settle_s=s.wake_settle_s,
                timeout_s=s.wake_timeout_s,
            )
            self._woken = True
            # The main firmware reports itself again (libbarrett re-reads VERS after a wake).
            self._pucks = census(link, dict.fromkeys(HAND_IDS, 2), s.reply_timeout_s)
            check_hand(self._pucks)
        table = self._pucks[HAND_IDS[0]].table()
        ft = self._ft_stat is not None
        self._motors, self._reader = set_up(link, self._pucks, table, s, ft=ft)
        self._life.advance(LifecycleState.CONFIGURED)

    def activate(self, *, initialize: bool | None = None, timeout_s: float | None = None) -> None:
        """Accept motion commands (configuring first if needed). ``initialize`` None runs HI
        only if ``configure`` woke the pucks (an awake hand keeps its zero and whatever it
        holds); True always; False never. ``state`` then holds a fresh snapshot."""
        checks.timeout_s_or_none("timeout_s", timeout_s)  # before configure sends anything
        if self._life.is_(LifecycleState.OPEN):
            self.configure()
        self._life.check_advance(LifecycleState.ACTIVE)
        if initialize or (initialize is None and self._woken):
            self._run_hi(timeout_s)
        self._life.advance(LifecycleState.ACTIVE)
        self.update()

    def deactivate(self) -> None:
        """Hold every digit where it is (MODE 3); still readable."""
        if self._life.is_(LifecycleState.ACTIVE):
            self.stop()
            self._life.advance(LifecycleState.CONFIGURED)

    def close(self) -> None:
        """Idle the motors (MODE 0) and let go of the bus (shut down with ``owns_bus``, even
        when the idle commands fail). Safe to call twice. Raises only graspio errors: a bus
        that fails to shut down is a `DisconnectedError`, after its port is closed anyway."""
        if self._life.is_(LifecycleState.CLOSED):
            self._release_bus()  # never opened, or open() failed: the bus is still ours
            return
        try:
            idle_all(self._link, self._motors, self._pucks)
        except GraspioError:
            pass  # the bus is gone; nothing more can be told to the pucks
        finally:
            self._life.advance(LifecycleState.CLOSED)
            self._motors = self._reader = None
            self._release_bus()

    def _release_bus(self) -> None:
        if self._owns_bus:
            self._owns_bus = False  # shut it once: python-can's slcan writes to the port again
            shut_down(self._link.bus, self._link.name)

    def __enter__(self) -> BarrettHand:
        try:
            self.open()
        except BaseException:
            with contextlib.suppress(GraspioError):  # the open error is the one to report
                self.close()  # no __exit__ follows a failed __enter__: release an owned bus
            raise
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    # -- reading -----------------------------------------------------------------------------

    def update(
        self,
        *,
        strain: bool = True,
        tactile: bool = True,
        ft: bool = True,
        tactile_max_age_s: float | None = None,
    ) -> HandState:
        """Read positions and the sensors asked for in one pass (`barrett_reader`).
        ``tactile_max_age_s`` also waits (bounded) until every pad's set is at most that old."""
        if self._reader is None:  # set by configure, cleared by close
            self._life.require(LifecycleState.CONFIGURED, LifecycleState.ACTIVE, action="update()")
            raise LifecycleError(f"{self._life.device} is not configured: call configure()")
        if self._motors is not None:
            self._motors.expire()  # a lapsed velocity is held before the positions are read
        self._last = state = self._reader.read(
            strain=strain, tactile=tactile, ft=ft, tactile_max_age_s=tactile_max_age_s
        )
        return state

    @property
    def state(self) -> HandState | None:
        """The last snapshot read (no I/O)."""
        return self._last

    @property
    def pucks(self) -> Mapping[int, PuckInfo]:
        """The census: what each puck (and the F/T sensor if awake) said about itself."""
        return dict(self._pucks)

    @property
    def firmware_version(self) -> int | None:
        return self._pucks[HAND_IDS[0]].vers if self._pucks else None

    @property
    def has_ft(self) -> bool:
        return self._ft_stat is not None

    @property
    def has_tactile(self) -> bool:
        return self._reader is not None and self._reader.tactile is not None

    @property
    def bus_stats(self) -> BusStats:
        """Demultiplexer counters: strays, overflows, stale and malformed frames, ..."""
        return self._link.stats()

    @property
    def tactile_timeouts(self) -> int:
        pipeline = self._reader.tactile if self._reader else None
        return pipeline.timeouts if pipeline else 0

    def tare_wrench(self) -> None:
        """Zero the F/T sensor (SET FT = 0, §6); the next update reads about zero."""
        if self._reader is None or not self._reader.has_ft:
            raise LifecycleError("no configured F/T sensor to tare")
        self._link.send_set(FT_ID, FT_TABLE.id("FT"), 0, wide=FT_TABLE.is_wide("FT"))

    # -- motion ------------------------------------------------------------------------------

    def initialize(self, timeout_s: float | None = None) -> HandState:
        """HI: fingers, then the spread, re-zero against their open stops (clears breakaway)."""
        self._active()
        self._run_hi(timeout_s)
        return self.update()

    def move_counts(
        self,
        targets: Mapping[HandDigit, int],
        *,
        velocity: int | None = None,
        torque: int | None = None,
        hold: bool | None = None,
        wait: bool = True,
        timeout_s: float | None = None,
    ) -> HandState | None:
        """Trapezoidal moves (MODE 5, E) to motor counts. ``velocity`` sets MV (counts/ms),
        ``torque`` MT (0 .. the ``torque_limit`` cap); both stay set for later moves. ``hold``
        True ends in position mode (HOLD 1: MODE 3 at the target), False in idle (HOLD 0),
        None keeps each puck's HOLD. With ``wait``: bounded, returns the snapshot after."""
        counts = {d: units.check_count(d, c) for d, c in by_digit(targets).items()}
        mv = None if velocity is None else {d: units.check_velocity(d, velocity) for d in counts}
        motors = self._limits(torque, timeout_s)
        motors.trapezoidal(counts, mv, torque, hold)
        return self.wait_for_motion(tuple(counts), timeout_s) if wait else None

    def move_rad(
        self,
        targets: Mapping[HandDigit, float],
        *,
        velocity_rad_s: float | None = None,
        torque: int | None = None,
        hold: bool | None = None,
        wait: bool = True,
        timeout_s: float | None = None,
    ) -> HandState | None:
        """`move_counts` to joint angles (rad) at a joint speed (rad/s)."""
        counts = {d: units.rad_to_count(d, r) for d, r in by_digit(targets).items()}
        speed = velocity_rad_s
        mv = None if speed is None else {d: units.velocity_to_counts_ms(d, speed) for d in counts}
        motors = self._limits(torque, timeout_s)
        motors.trapezoidal(counts, mv, torque, hold)
        return self.wait_for_motion(tuple(counts), timeout_s) if wait else None

    def set_velocity_counts(
        self,
        velocities: Mapping[HandDigit, int],
        *,
        deadline_s: float = motion.DEFAULT_VELOCITY_DEADLINE_S,
        limit: int | None = None,
        torque: int | None = None,
    ) -> None:
        """Velocity mode (MODE 4, TSTOP 0): V counts/ms, closing positive, clamped to MV (limit).
        Returns at once; each digit named moves until renewed or ``deadline_s`` from now, when
        the next command or update holds it (`barrett_motion`: the pucks have no watchdog)."""
        v, mv, hold_s = motion.velocity_counts(velocities, limit, deadline_s)
        self._limits(torque).velocity(v, mv, torque, hold_s)

    def set_velocity_rad_s(
        self,
        velocities: Mapping[HandDigit, float],
        *,
        deadline_s: float = motion.DEFAULT_VELOCITY_DEADLINE_S,
        limit_rad_s: float | None = None,
        torque: int | None = None,
    ) -> None:
        """`set_velocity_counts` with joint speeds (and the MV limit) in rad/s."""
        v, mv, hold_s = motion.velocity_rad_s(velocities, limit_rad_s, deadline_s)
        self._limits(torque).velocity(v, mv, torque, hold_s)

    def open_digits(
        self,
        digits: Sequence[HandDigit] = FINGERS,
        *,
        velocity: int | None = None,
        torque: int | None = None,
        wait: bool = True,
    ) -> HandState | None:
        """CMD O: open to OT. ``velocity`` (MV, counts/ms) and ``torque`` (MT) as for moves."""
        return self._command(digits, Cmd.O, velocity, torque, wait)

    def close_digits(
        self,
        digits: Sequence[HandDigit] = FINGERS,
        *,
        velocity: int | None = None,
        torque: int | None = None,
        wait: bool = True,
    ) -> HandState | None:
        """CMD C: close to CT, or until an object stalls the motor for TSTOP ms."""
        return self._command(digits, Cmd.C, velocity, torque, wait)

    def stop(self, digits: Sequence[HandDigit] = ALL_DIGITS) -> None:
        """Position mode (MODE 3) holding where the digits are now."""
        self._active().set_modes(digits_in_order(digits), Mode.PID)

    def idle(self, digits: Sequence[HandDigit] = ALL_DIGITS) -> None:
        """MODE 0: motors off (the worm drives keep a finger's squeeze)."""
        self._active().set_modes(digits_in_order(digits), Mode.IDLE)

    def wait_for_motion(
        self, digits: Sequence[HandDigit] = ALL_DIGITS, timeout_s: float | None = None
    ) -> HandState:
        """Poll MODE until each digit's move has ended (MODE 0, or 3 with HOLD); bounded by
        ``timeout_s`` (default: full travel at MV, twice, plus TSTOP and 1 s)."""
        bound = checks.timeout_s_or_none("timeout_s", timeout_s)
        motors = self._active()
        chosen = digits_in_order(digits)
        bound = motors.move_bound_s(chosen, _FULL) if bound is None else bound
        motors.wait_done(chosen, bound, "finish its move")
        return self.update()

    # -- internals ---------------------------------------------------------------------------

    def _active(self) -> DigitCommander:
        self._life.require_active("moving it")
        if self._motors is None:  # set with the reader by configure: never None when active
            raise NotActiveError(f"{self._life.device} is not set up: call activate()")
        self._motors.expire()  # a lapsed velocity is held before any new command
        return self._motors

    def _limits(self, torque: int | None, timeout_s: float | None = None) -> DigitCommander:
        """Check the torque limit (MT, 0..the hand's torque_limit) and the wait's bound, then
        require activation: all before any frame."""
        if torque is not None:
            checks.integral_in_range("torque", torque, 0, self.settings.torque_limit)
        checks.timeout_s_or_none("timeout_s", timeout_s)
        return self._active()

    def _run_hi(self, timeout_s: float | None) -> None:
        assert self._motors is not None
        bound = checks.timeout_s_or_none("timeout_s", timeout_s)
        self._motors.initialize(self.settings.init_timeout_s if bound is None else bound)
        self._woken = False

    def _command(
        self,
        digits: Sequence[HandDigit],
        cmd: Cmd,
        velocity: int | None,
        torque: int | None,
        wait: bool,
    ) -> HandState | None:
        chosen = digits_in_order(digits)
        mv = None if velocity is None else {d: units.check_velocity(d, velocity) for d in chosen}
        self._limits(torque).command(chosen, cmd, mv, torque)
        return self.wait_for_motion(chosen) if wait else None
