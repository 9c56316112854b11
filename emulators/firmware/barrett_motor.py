"""A BH8-280 hand puck (11..14: F1, F2, F3, spread): the motor-puck property table of its
firmware, the motor, the strain gauge and the tactile pad (barrett-can.md §3-§5; specs/README.md,
Barrett).

- Main table: ``motor_table(firmware)`` (175 by default; 142 and the other revisions the codec
  knows work too). Defaults are §3.5's (fingers / spread): CT 195000 / 35950, OT 0, DP 45000 /
  17975, MV 200 / 50, ACCEL 200, MT 3300, HOLD 0 / 1, TSTOP 50 / 150, CTS 4096, IPNM 20000, GRPA/B/C
  0, 7, 5, PIDX 1..4. ROLE is BHAND, plus STRAIN on the fingers and TACT where a pad is fitted
  (tactile on and the table has TACT, i.e. firmware >= 142). TACTID (>= 145) reads 1 with a pad and
  -2 (the init error) without.
- GET P answers group 3: the fingers DLC 6 (motor encoder P, then the inner-link encoder), the
  spread DLC 3; 22-bit with the 0x80 marker (§2.3), wrapped to 22 bits. SET P redefines P.
- SG (fingers): 2000 at rest plus `SG_PER_N` a newton of fingertip force, 12-bit; the spread has
  no strain gauge and reads 0.
- A packed-torque frame (``AA`` + 4 x 14 bits, §2.3) sets T from the slot PIDX names.
- Control runs at ``1 / tick_s`` (1 kHz) on a fixed grid from ``start_s``; idle stretches are
  skipped. A SET between ticks is taken at the next tick.
- A plant with physics of its own (the pybullet world) may follow the drive train: if it has
  ``follow(finger, inner_rad, outer_rad, torque_limit_nm)`` (finger pucks) or
  ``follow_spread(spread_rad)`` (the spread puck), the puck calls it at power-up and after every
  control tick with the mechanism's angles and MT / IPNM (N m at the motor), and while its motor
  runs the puck's next event is its next tick, so a real-time host runs every tick on time.
  Optional and duck-typed: `AnalyticHandPlant` has neither and behaves as before.

``mech`` (the drive train) and ``motion`` (the motor control) are open for tests and for a world
that draws the hand; drivers see only frames.
"""

from __future__ import annotations

from collections.abc import Callable
from math import floor

from graspio.emulators.barrett_plant import AnalyticHandPlant, HandPlant
from graspio.emulators.firmware.barrett_mechanism import (
    FingerMechanism,
    Mechanism,
    SpreadMechanism,
)
from graspio.emulators.firmware.barrett_motion import MotorMotion
from graspio.emulators.firmware.barrett_puck import Puck
from graspio.emulators.firmware.barrett_tactile import TactilePad
from graspio.emulators.firmware.barrett_timing import REFERENCE_TIMING, BarrettTiming
from graspio.protocols import barrett_puck as codec
from graspio.protocols.barrett_properties import (
    ROLE_STRAIN,
    ROLE_TACT,
    TACTID_INIT_ERROR,
    PropertyTable,
    PuckRole,
    motor_table,
)
from graspio.protocols.can_frame import CanFrame

DEFAULT_FIRMWARE = 175
SG_REST = 2000
SG_PER_N = 100.0
"""Strain-gauge counts a newton of fingertip force: about +-2000 counts for +-2 kg (§4)."""
SG_MAX = 0xFFF
_POSITION_MASK = (1 << codec.POSITION_BITS) - 1

_HAND_DEFAULTS = {
    "ACCEL": 200, "OT": 0, "CTS": 4096, "IPNM": 20000, "MT": 3300,
    "GRPA": 0, "GRPB": 7, "GRPC": 5, "TIE": 0, "MCV": 200, "MOV": 200,
    "OTEMP": 60, "PTEMP": 0, "POLES": 6, "IKI": 204, "IKP": 500, "IKCOR": 102,
    "IOFF": 0, "IVEL": -75, "DS": 25600, "KP": 500, "KD": 5000, "KI": 0,
    "HSG": 0, "LSG": 0, "TEMP": 30, "THERM": 30, "VBUS": 48, "MODE": 0,
}  # fmt: skip
_FINGER_DEFAULTS = {"CT": 195000, "DP": 45000, "MV": 200, "HOLD": 0, "TSTOP": 50}
_SPREAD_DEFAULTS = {"CT": 35950, "DP": 17975, "MV": 50, "HOLD": 1, "TSTOP": 150}


def default_sn(node_id: int) -> int:
    """Serial numbers distinct per node (ours)."""
    return 4000 + node_id


def hand_defaults(node_id: int, table: PropertyTable, has_pad: bool) -> dict[str, int]:
    """Main-firmware property defaults of hand puck ``node_id`` (§3.5)."""
    finger = node_id != codec.SPREAD_ID
    values = {**_HAND_DEFAULTS, **(_FINGER_DEFAULTS if finger else _SPREAD_DEFAULTS)}
    values["PIDX"] = node_id - codec.HAND_IDS[0] + 1
    if "TACTID" in table:
        values["TACTID"] = 1 if has_pad else TACTID_INIT_ERROR
    return values


def _wrap22(value: int) -> int:
    raw = value & _POSITION_MASK
    return raw - (1 << codec.POSITION_BITS) if raw >> (codec.POSITION_BITS - 1) else raw


class HandPuck(Puck):
    """Hand puck ``node_id`` (11..14) on ``plant``. ``start_counts``: where the motor is at
    power-up (counts from the open stop; P reads 0 there until a HI re-zeroes it)."""

    def __init__(
        self,
        node_id: int,
        *,
        firmware: int = DEFAULT_FIRMWARE,
        tactile: bool = True,
        plant: HandPlant | None = None,
        timing: BarrettTiming = REFERENCE_TIMING,
        start_s: float = 0.0,
        sn: int | None = None,
        start_counts: float = 0.0,
    ) -> None:
        if node_id not in codec.HAND_IDS:
            raise ValueError(f"hand pucks are {codec.HAND_IDS}, not {node_id}")
        table = motor_table(firmware)
        self.finger: int | None = None if node_id == codec.SPREAD_ID else node_id - 10
        has_pad = tactile and "TACT" in table
        role = int(PuckRole.BHAND)
        if self.finger is not None:
            role |= ROLE_STRAIN
        if has_pad:
            role |= ROLE_TACT
        super().__init__(
            node_id,
            role=role,
            vers=firmware,
            sn=default_sn(node_id) if sn is None else sn,
            main_table=table,
            defaults=hand_defaults(node_id, table, has_pad),
            timing=timing,
            start_s=start_s,
        )
        self.plant: HandPlant = AnalyticHandPlant() if plant is None else plant
        self.mech: Mechanism = (
            SpreadMechanism(start_counts)
            if self.finger is None
            else FingerMechanism(self.finger, self.plant, start_counts)
        )
        self.motion = MotorMotion(self.mech, self.props, timing)
        self.pad = TactilePad(node_id - 10, self.plant, timing) if has_pad else None
        self._start_s = start_s
        self._ticks = 0
        hook = "follow" if self.finger is not None else "follow_spread"
        self._follow: Callable[..., object] | None = getattr(self.plant, hook, None)
        self._tell_plant()

    # -- observation ---------------------------------------------------------------------------

    @property
    def mode(self) -> int:
        return self.motion.mode

    @property
    def position(self) -> int:
        """P as a GET would read it (before the 22-bit wrap)."""
        return self.motion.position

    @property
    def fingertip_force_n(self) -> float:
        if self.finger is None or not self.mech.touching:
            return 0.0
        return max(self.plant.fingertip_force_n(self.finger, self.motion.motor_torque_nm), 0.0)

    @property
    def strain(self) -> int:
        """SG: 12-bit, `SG_REST` with no load (fingers only)."""
        if self.finger is None:
            return 0
        return min(max(round(SG_REST + SG_PER_N * self.fingertip_force_n), 0), SG_MAX)

    # -- Puck hooks ----------------------------------------------------------------------------

    def _dynamic(self, name: str) -> int | None:
        if name == "MODE":
            return self.motion.mode
        if name == "P":
            return self.motion.position
        if name == "JP":
            return self.motion.inner_position if self.finger is not None else 0
        if name == "SG":
            return self.strain
        if name == "TACT" and self.pad is not None:
            return int(self.pad.format)
        return None

    def _get(self, name: str, now_s: float) -> None:
        ready_s = now_s + self.timing.reply_latency_s
        if name == "P":
            p = _wrap22(self.motion.position)
            secondary = None if self.finger is None else _wrap22(self.motion.inner_position)
            data = codec.encode_position(p, secondary)
            self.emit(codec.Group.POSITION, data, ready_s, "P")
        elif name == "TACT" and self.pad is not None and self.pad.request(now_s):
            return  # the frames go out when the acquisition completes
        else:
            super()._get(name, now_s)

    def _on_set(self, name: str, value: int, now_s: float) -> None:
        motion = self.motion
        if name == "MODE":
            motion.set_mode(value)
        elif name == "CMD":
            motion.command(value)
        elif name == "M":
            motion.move_to(value)
        elif name == "P":
            motion.define_position(value)
        elif name == "TACT" and self.pad is not None:
            self.pad.set_tact(value, now_s, self.fingertip_force_n)

    def _special_frame(self, frame: CanFrame, now_s: float) -> bool:
        data = frame.data
        if len(data) != 8 or data[0] != codec.PACKED_TORQUE_HEADER:
            return False
        slot = self.props.get("PIDX", 0)
        if 1 <= slot <= codec.TORQUE_SLOTS:
            self.props["T"] = codec.unpack_torques(data)[slot - 1]
        return True

    def _on_ready(self, now_s: float) -> None:
        self.motion.halt()
        self.motion.zero_here()
        if self.pad is not None:
            self.pad.reset()

    def _on_reset(self, now_s: float) -> None:
        self.motion.halt()
        if self.pad is not None:
            self.pad.reset()

    def _next_internal_s(self) -> float | None:
        candidates = (super()._next_internal_s(), self._pad_ready_s(), self._next_tick_s())
        times = [t for t in candidates if t is not None]
        return min(times) if times else None

    def _next_tick_s(self) -> float | None:
        """For a following plant, the next control tick while the motor runs: its world moves
        on its own clock, so a host wakes the puck for every tick instead of catching up later
        against a world that has moved on. None otherwise (ticks are then run lazily)."""
        if self._follow is None or not (self.awake and self.motion.active):
            return None
        return self._start_s + (self._ticks + 1) * self.timing.tick_s

    def _pad_ready_s(self) -> float | None:
        return None if self.pad is None else self.pad.next_ready_s()

    def _fire(self, t_s: float) -> None:
        super()._fire(t_s)
        if self.pad is not None:
            for group, data in self.pad.complete(t_s, self.fingertip_force_n):
                self.emit(group, data, t_s, "TACT")

    def _run_to(self, t_s: float) -> None:
        dt_s = self.timing.tick_s
        last = floor((t_s - self._start_s) / dt_s + 1e-9)
        motion = self.motion
        while self._ticks < last:
            if not (self.awake and motion.active):
                self._ticks = last  # nothing moves until a command: skip the stretch
                return
            self._ticks += 1
            motion.tick(dt_s)
            if self._follow is not None:
                self._tell_plant()

    def _tell_plant(self) -> None:
        """Tell a following plant where the drive train is (see the module docstring)."""
        follow = self._follow
        if follow is None:
            return
        mech = self.mech
        if isinstance(mech, FingerMechanism):
            source = self.props if self.awake else self._defaults
            ipnm, mt = source.get("IPNM", 0), abs(source.get("MT", 0))
            follow(mech.finger, mech.inner_rad, mech.outer_rad, mt / ipnm if ipnm > 0 else 0.0)
        else:
            follow(mech.angle_rad)
