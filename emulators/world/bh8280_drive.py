"""The BH8-280's motors in the world: each finger's joints follow the firmware's drive train, the
TorqueSwitch is a gear constraint that breaks away (sim-pybullet.md §2.4-§2.5).

The firmware (`barrett_mechanism`) owns the motor kinematics and tells the world where it drives
each link (`HandDrive.command`, through the plant's ``follow`` hook, every control tick); the
world answers where objects really stop the links. Before each physics step every driven joint
gets a velocity motor toward its command: the command's own speed (feed-forward, from the change
since the last step) plus the error over one step. The motor's force limit models the worm drive:

- closing, the torque is limited to what the motor's MT gives (``torque_limit_nm`` at the motor
  times `NEWTONS_PER_MOTOR_NM` makes the fingertip force at the pad's middle, the analytic plant's
  15 N at MT 3300; the inner joint gets 125 / 93.75 times the outer's, the two worm ratios),
  plus what it takes to follow the command's acceleration;
- holding, opening, or pushed back by an object, the limit is `HOLD_NM`: the worm drives are not
  backdrivable (a closing joint pushed back by more than `BACKDRIVE_RAD` stops there and holds
  until the push is weaker than its motor again).

A link an object blocks (a contact whose normal opposes the link's closing) goes on being pressed
with the closing torque while the firmware's command stands still: the squeeze the worm keeps.

A link counts as stalled on an object when its motor presses at `BREAKAWAY_FRACTION` of its
closing torque or more (or is held against a push), it moves slower than `STALL_RAD_S` (or
lags its command by `LAG_STALL_RAD`), and a blocking contact is on it. A stalled distal link is
the firmware's outer contact (`outer_contact_rad`).

TorqueSwitch: while engaged a JOINT_GEAR constraint (ratio -3, ``erp`` 1) makes the outer joint
follow the inner at 1/3, plus the firmware's breakaway offset (its relative position target);
the outer motor is off. When the inner link stalls on an object the gear is removed (breakaway),
the inner joint is locked where it stopped (the firmware's inner contact, `inner_contact_rad`)
and the outer joint is driven on its own. The lock lets go when the firmware opens the inner link
2 deg past it; the gear comes back when the finger is at its open stop again (the clutch
re-engages there, and HI winds the offset out).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from graspio.emulators.barrett_plant import DEFAULT_NEWTONS_PER_MOTOR_NM
from graspio.emulators.world.bh8280_geometry import (
    DISTAL_KG,
    DISTAL_M,
    FINGERS,
    INNER_KG,
    INNER_M,
    INNER_MAX_RAD,
    OUTER_MAX_RAD,
    PAD_ROW_M,
    PAD_ROWS,
    PAD_START_M,
    SPREAD_MAX_RAD,
    distal_link,
    inner_link,
    knuckle_link,
)
from graspio.emulators.world.bh8280_reader import HandReader
from graspio.emulators.world.engine import World

NEWTONS_PER_MOTOR_NM = DEFAULT_NEWTONS_PER_MOTOR_NM
"""Fingertip force a N m of motor torque: the analytic plant's (15 N at MT 3300)."""
DEFAULT_TORQUE_LIMIT_NM = 3300 / 20000
"""The motor's torque limit until the firmware says otherwise: MT 3300 at IPNM 20000."""
PAD_LEVER_M = PAD_START_M + PAD_ROWS * PAD_ROW_M / 2
"""Distal joint to the pad's middle: where the rated fingertip force acts."""
INNER_TO_OUTER_TORQUE = 125.0 / 93.75
"""Joint torque ratio of the two drives at one motor torque (125:1 proximal, 93.75:1 distal)."""
HOLD_NM = 5.0
"""A joint the worm holds (or opens) resists up to this (N m): far above any closing torque."""
SPREAD_NM = 5.0
BACKDRIVE_RAD = 0.003
STALL_RAD_S = 0.05
LAG_STALL_RAD = math.radians(5.0)
"""A closing joint this far behind its command against an object counts as stalled too (a fast
close that shoves the object rather than stopping dead)."""
BREAKAWAY_FRACTION = 0.8
GEAR_RATIO = -3.0
GEAR_ERP = 1.0
GEAR_MAX_FORCE = 50.0
OPEN_STOP_RAD = 0.02
"""The inner link counts as at its open stop within this (rad): the clutch re-engages there."""
UNLOCK_RAD = math.radians(2.0)
"""The locked inner link lets go when the firmware opens it this far below the lock."""
V_MAX_RAD_S = 40.0
SQUEEZE_RAD = math.radians(2.0)
SQUEEZE_RAD_S = 0.1
"""A link an object blocks keeps being pressed (at this creep speed, so the motor saturates)
while its command is at most `SQUEEZE_RAD` behind it: the command stopped where the firmware
heard of the contact, a little short of or past where the link sits."""

# Inertias about the joints (kg m^2): the links as point masses at their middles, the distal
# link bent 42 deg; enough for the acceleration part of the closing torque.
_INNER_INERTIA = INNER_KG * (INNER_M / 2) ** 2 + DISTAL_KG * (INNER_M + DISTAL_M / 2) ** 2
_OUTER_INERTIA = DISTAL_KG * (DISTAL_M / 2) ** 2


@dataclass
class _Joint:
    """One driven joint: its command and what its motor last did."""

    index: int
    cmd: float = 0.0
    last_cmd: float = 0.0
    feed: float = 0.0
    peak: float = 0.0
    mode: str = "hold"
    """What its motor did this step: "hold" (the worm), "press" (closing at its torque limit),
    "pushed" (closing, but pushed back: held)."""


@dataclass
class FingerDrive:
    """Finger 1..3's joints (the spread joint is None on F3) and its TorqueSwitch state."""

    finger: int
    spread: _Joint | None
    inner: _Joint
    outer: _Joint
    torque_limit_nm: float = DEFAULT_TORQUE_LIMIT_NM
    gear: int | None = None
    gear_target: float = 0.0
    lock_rad: float | None = None
    breakaways: int = 0

    @property
    def engaged(self) -> bool:
        """The TorqueSwitch couples the outer link to the inner (the gear exists)."""
        return self.gear is not None

    def outer_torque_nm(self) -> float:
        return max(self.torque_limit_nm, 0.0) * NEWTONS_PER_MOTOR_NM * PAD_LEVER_M

    def inner_torque_nm(self) -> float:
        return self.outer_torque_nm() * INNER_TO_OUTER_TORQUE


class HandDrive:
    """The motors of hand ``body`` in ``world``, run from a step hook."""

    def __init__(self, world: World, body: int) -> None:
        self.world = world
        self.body = body
        self.fingers: dict[int, FingerDrive] = {}
        for finger in FINGERS:
            spread = None if finger == 3 else _Joint(knuckle_link(finger))
            drive = FingerDrive(
                finger, spread, _Joint(inner_link(finger)), _Joint(distal_link(finger))
            )
            self.fingers[finger] = drive
            self._engage(drive)
        self._joints = [
            j.index
            for d in self.fingers.values()
            for j in (d.spread, d.inner, d.outer)
            if j is not None
        ]
        self.reader = HandReader(world, body, self._joints)
        self.joint = self.reader.joint
        self.contacts = self.reader.contacts
        self.normal_force_n = self.reader.normal_force_n
        self.blocking = self.reader.blocking
        world.add_step_hook(self._on_step)

    # -- commands (the firmware's drive train) -----------------------------------------------------

    def command(
        self, finger: int, inner_rad: float, outer_rad: float, torque_limit_nm: float | None = None
    ) -> None:
        """Where the firmware drives finger 1..3 (inner-link angle, outer link relative to the
        inner, rad; kept within the joints' ranges) and its motor torque limit (N m at the
        motor; None keeps it)."""
        drive = self.fingers[finger]
        drive.inner.cmd = min(max(float(inner_rad), 0.0), INNER_MAX_RAD)
        drive.outer.cmd = min(max(float(outer_rad), 0.0), OUTER_MAX_RAD)
        if torque_limit_nm is not None:
            drive.torque_limit_nm = float(torque_limit_nm)

    def set_spread(self, spread_rad: float) -> None:
        """Where the firmware drives the spread (F1 and F2 alike, rad)."""
        for drive in self.fingers.values():
            if drive.spread is not None:
                drive.spread.cmd = min(max(float(spread_rad), 0.0), SPREAD_MAX_RAD)

    def _stalled(self, joint: _Joint, press_nm: float, link: int) -> bool:
        """``joint``'s motor presses to close at its limit but has stopped (or fallen
        `LAG_STALL_RAD` behind its command), and an object on ``link`` is in the way."""
        reading = self.joint(joint.index)
        pressing = joint.mode == "pushed" or (
            joint.mode == "press" and reading.torque_nm >= BREAKAWAY_FRACTION * press_nm
        )
        held_up = (
            reading.velocity_rad_s < STALL_RAD_S or joint.cmd - reading.position_rad > LAG_STALL_RAD
        )
        return pressing and held_up and self.blocking(link)

    # -- what stops the links -------------------------------------------------------------------

    def inner_contact_rad(self, finger: int) -> float | None:
        """The inner link's angle where an object holds it (the TorqueSwitch broke away), else
        None. Checks for a stall first, so the firmware hears of it within a control tick."""
        drive = self.fingers[finger]
        self._check_breakaway(drive)
        return drive.lock_rad

    def outer_contact_rad(self, finger: int) -> float | None:
        """The outer link's present angle (relative to the inner) when an object stops the distal
        link (its motor, the inner one while the gear couples them, stalled on it), else None."""
        drive = self.fingers[finger]
        if drive.engaged:
            stalled = self._stalled(drive.inner, drive.inner_torque_nm(), drive.outer.index)
        else:
            stalled = self._stalled(drive.outer, drive.outer_torque_nm(), drive.outer.index)
        return self.joint(drive.outer.index).position_rad if stalled else None

    def _check_breakaway(self, drive: FingerDrive) -> None:
        if drive.lock_rad is not None:
            return
        if self._stalled(drive.inner, drive.inner_torque_nm(), drive.inner.index):
            if drive.gear is not None:
                self.world.p.removeConstraint(drive.gear)
                drive.gear = None
            drive.lock_rad = self.joint(drive.inner.index).position_rad
            drive.breakaways += 1

    def _engage(self, drive: FingerDrive) -> None:
        p = self.world.p
        drive.gear_target = _gear_target(drive)
        gear = p.createConstraint(
            self.body, drive.inner.index, self.body, drive.outer.index, p.JOINT_GEAR,
            [1, 0, 0], [0, 0, 0], [0, 0, 0],
        )  # fmt: skip
        p.changeConstraint(
            gear,
            gearRatio=GEAR_RATIO,
            maxForce=GEAR_MAX_FORCE,
            erp=GEAR_ERP,
            relativePositionTarget=drive.gear_target,
        )
        drive.gear = int(gear)
        drive.lock_rad = None

    # -- the step hook ----------------------------------------------------------------------------

    def _on_step(self, t_s: float, dt_s: float) -> None:
        p = self.world.p
        velocities: list[float] = []
        forces: list[float] = []
        for drive in self.fingers.values():
            self._switch(drive)
            if drive.spread is not None:
                v, f = self._motor(drive.spread, drive.spread.cmd, 0.0, 0.0, dt_s)
                velocities.append(v)
                forces.append(max(f, SPREAD_NM))
            held = drive.lock_rad is not None and drive.inner.cmd >= drive.lock_rad
            target = drive.lock_rad if held and drive.lock_rad is not None else drive.inner.cmd
            inertia = _INNER_INERTIA if drive.engaged else _INNER_INERTIA - _OUTER_INERTIA
            squeeze = self.blocking(drive.inner.index) or (
                drive.engaged and self.blocking(drive.outer.index)
            )
            v, f = self._motor(
                drive.inner, target, drive.inner_torque_nm(), inertia, dt_s,
                held=held, squeeze=squeeze,
            )  # fmt: skip
            velocities.append(v)
            forces.append(f)
            if drive.engaged:
                outer = drive.outer
                outer.feed, outer.last_cmd = (outer.cmd - outer.last_cmd) / dt_s, outer.cmd
                velocities.append(0.0)
                forces.append(0.0)  # the gear drives it
            else:
                v, f = self._motor(
                    drive.outer, drive.outer.cmd, drive.outer_torque_nm(), _OUTER_INERTIA, dt_s,
                    squeeze=self.blocking(drive.outer.index),
                )  # fmt: skip
                velocities.append(v)
                forces.append(f)
        p.setJointMotorControlArray(
            self.body, self._joints, p.VELOCITY_CONTROL, targetVelocities=velocities, forces=forces
        )

    def _switch(self, drive: FingerDrive) -> None:
        """The TorqueSwitch's transitions before a step."""
        self._check_breakaway(drive)
        inner = self.joint(drive.inner.index)
        if drive.lock_rad is not None:
            if drive.inner.cmd < drive.lock_rad - UNLOCK_RAD:
                drive.lock_rad = None  # opening: the link follows the motor again
            elif drive.inner.cmd >= drive.lock_rad > inner.position_rad:
                drive.lock_rad = inner.position_rad  # held, but eased out of a penetration
        if drive.gear is None and drive.lock_rad is None:
            if drive.inner.cmd <= 1e-6 and inner.position_rad <= OPEN_STOP_RAD:
                self._engage(drive)
        elif drive.gear is not None:
            target = _gear_target(drive)
            if target != drive.gear_target:
                drive.gear_target = target
                self.world.p.changeConstraint(
                    drive.gear,
                    gearRatio=GEAR_RATIO,
                    maxForce=GEAR_MAX_FORCE,
                    erp=GEAR_ERP,
                    relativePositionTarget=target,
                )

    def _motor(
        self,
        joint: _Joint,
        target: float,
        press_nm: float,
        inertia: float,
        dt_s: float,
        *,
        held: bool = False,
        squeeze: bool = False,
    ) -> tuple[float, float]:
        """(target velocity, force limit) of ``joint``'s motor toward ``target`` this step; the
        feed-forward is the firmware command's own speed unless ``held`` (a locked link).
        ``squeeze``: an object blocks the link, so the motor goes on pressing it with its
        torque limit while the command is not opening (and not `SQUEEZE_RAD` behind)."""
        reading = self.joint(joint.index)
        q = reading.position_rad
        feed = 0.0 if held else (joint.cmd - joint.last_cmd) / dt_s
        accel = (feed - joint.feed) / dt_s
        joint.last_cmd, joint.feed = joint.cmd, feed
        if held:
            joint.peak, joint.mode = q, "hold"
            if reading.velocity_rad_s < -STALL_RAD_S:
                # Pushed out of the object it sank into (a fast close): give way that far only.
                return 0.0, press_nm
            return 0.0, HOLD_NM  # locked: the worm holds the link where it is
        error = target - q
        v = max(-V_MAX_RAD_S, min(feed + error / dt_s, V_MAX_RAD_S))
        squeezing = squeeze and feed >= 0.0 and error > -SQUEEZE_RAD
        if press_nm <= 0.0 or not (squeezing or v > 0.0):
            joint.peak, joint.mode = q, "hold"
            return v, HOLD_NM  # holding or opening: the worm
        if squeezing:
            v = max(v, SQUEEZE_RAD_S)
        if q < joint.peak - BACKDRIVE_RAD:
            if reading.torque_nm >= press_nm:
                joint.mode = "pushed"
                return 0.0, HOLD_NM  # pushed back harder than the motor presses: it holds
            joint.peak = q  # the push has eased: press on from here
        joint.peak, joint.mode = max(joint.peak, q), "press"
        return v, min(press_nm + inertia * max(accel, 0.0), HOLD_NM)


def _gear_target(drive: FingerDrive) -> float:
    """The gear's relative position target: inner - 3 outer = -3 x the firmware's breakaway."""
    breakaway = max(drive.outer.cmd - drive.inner.cmd / 3.0, 0.0)
    return -3.0 * breakaway
