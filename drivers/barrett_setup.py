"""``configure`` for the BarrettHand: read the pucks' settings, cap MT, start the tactile pads,
and build the two halves the hand runs on (`DigitCommander` for motion, `HandReader` for
``update``). Nothing here moves a motor.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TypedDict

from graspio.drivers import barrett_state as units
from graspio.drivers import checks
from graspio.drivers.barrett_bus import PropertyRequest, PuckLink
from graspio.drivers.barrett_census import PuckInfo
from graspio.drivers.barrett_motion import PUCKS, DigitCommander
from graspio.drivers.barrett_reader import HandReader
from graspio.drivers.interfaces import ALL_DIGITS
from graspio.protocols.barrett_properties import TACTID_INIT_ERROR, Mode, PropertyTable, TactState
from graspio.protocols.barrett_puck import HAND_IDS, Group

__all__ = ["HandOptions", "HandSettings", "set_up"]

_READ = ("HOLD", "TSTOP", "MV", "GRPA", "GRPB", "GRPC")


@dataclass(frozen=True, slots=True)
class HandSettings:
    """`BarrettHand`'s options (seconds on the injected clock; see its constructor)."""

    tactile: bool = True
    torque_limit: int = units.DEFAULT_TORQUE
    reply_timeout_s: float = 0.05
    discovery_timeout_s: float = 0.02
    wake_spacing_s: float = 0.01
    wake_settle_s: float = 0.5
    wake_timeout_s: float = 2.0
    init_timeout_s: float = 6.0
    poll_interval_s: float = 0.01
    tactile_timeout_s: float = 0.05
    breakaway_counts: int = units.BREAKAWAY_COUNTS

    def __post_init__(self) -> None:
        units.check_torque(self.torque_limit)
        for name in (
            "reply_timeout_s",
            "discovery_timeout_s",
            "wake_timeout_s",
            "init_timeout_s",
            "poll_interval_s",
            "tactile_timeout_s",
        ):
            checks.timeout_s(name, getattr(self, name))
        checks.finite_non_negative("wake_spacing_s", self.wake_spacing_s)
        checks.finite_non_negative("wake_settle_s", self.wake_settle_s)
        top = units.FINGER_MAX_COUNT
        checks.integral_in_range("breakaway_counts", self.breakaway_counts, 0, top)


class HandOptions(TypedDict, total=False):
    """`HandSettings` as keyword arguments of `BarrettHand` (typed ``**options``)."""

    tactile: bool
    torque_limit: int
    reply_timeout_s: float
    discovery_timeout_s: float
    wake_spacing_s: float
    wake_settle_s: float
    wake_timeout_s: float
    init_timeout_s: float
    poll_interval_s: float
    tactile_timeout_s: float
    breakaway_counts: int


def set_up(
    link: PuckLink,
    pucks: Mapping[int, PuckInfo],
    table: PropertyTable,
    settings: HandSettings,
    *,
    ft: bool,
) -> tuple[DigitCommander, HandReader]:
    """Read HOLD, TSTOP, MV, the groups (and TACTID) of the awake hand pucks; write the MT cap;
    select FULL tactile (which answers a first set by itself)."""
    wanted = [p for p in HAND_IDS if settings.tactile and pucks[p].has_tactile]
    tactile = wanted if "TACT" in table else []
    requests = [PropertyRequest(p, table.id(n), n) for p in HAND_IDS for n in _READ]
    if "TACTID" in table:
        requests += [PropertyRequest(p, table.id("TACTID"), "TACTID") for p in tactile]
    values = link.get_properties(requests, settings.reply_timeout_s)
    group_ok = all(
        int(Group.HAND) in {values[(p, table.id(g))] for g in ("GRPA", "GRPB", "GRPC")}
        for p in HAND_IDS
    )
    motors = DigitCommander(
        link,
        table,
        group_ok=group_ok,
        reply_timeout_s=settings.reply_timeout_s,
        poll_interval_s=settings.poll_interval_s,
    )
    for digit, puck in PUCKS.items():
        motors.hold[digit] = values[(puck, table.id("HOLD"))]
        motors.tstop[digit] = tstop = values[(puck, table.id("TSTOP"))]
        if tstop > 0:
            motors.move_tstop[digit] = tstop
        motors.mv[digit] = values[(puck, table.id("MV"))]
        motors.mt[digit] = -1  # not read: the cap is always written
    motors.set_cached(ALL_DIGITS, "MT", settings.torque_limit)
    if "TACTID" in table:
        tactile = [p for p in tactile if values[(p, table.id("TACTID"))] != TACTID_INIT_ERROR]
    reader = HandReader(
        link,
        HAND_IDS,
        table,
        group_ok=group_ok,
        strain_pucks=[p for p in HAND_IDS if pucks[p].has_strain],
        tactile_pucks=tactile,
        ft=ft,
        reply_timeout_s=settings.reply_timeout_s,
        tactile_timeout_s=settings.tactile_timeout_s,
        breakaway_counts=settings.breakaway_counts,
    )
    if reader.tactile is not None:
        for puck in reader.tactile.pucks:
            link.send_set(puck, table.id("TACT"), TactState.FULL, wide=False)
        reader.tactile.started(link.clock.now())
    return motors, reader


def idle_all(link: PuckLink, motors: DigitCommander | None, pucks: Mapping[int, PuckInfo]) -> None:
    """MODE 0 on every motor puck (closing): through ``motors`` once configured, else directly
    on a hand that was opened awake and never configured (a sleeping one has nothing to idle)."""
    if motors is not None:
        motors.set_modes(ALL_DIGITS, Mode.IDLE)
    elif pucks[HAND_IDS[0]].awake:
        mode = pucks[HAND_IDS[0]].table().id("MODE")
        for puck in HAND_IDS:
            link.send_set(puck, mode, Mode.IDLE, wide=False)
