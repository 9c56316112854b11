"""What the BH8-280's motors and plants read of the world, cached per physics step: joint states
and the hand's contacts (so a 1 kHz firmware costs one pybullet query per 240 Hz step).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from graspio.emulators.world.engine import World

CONTACT_N = 0.01
"""Normal force (N) above which a contact point counts."""


@dataclass(frozen=True, slots=True)
class JointReading:
    position_rad: float
    velocity_rad_s: float
    torque_nm: float
    """The joint motor's applied torque (N m), closing positive."""


class HandReader:
    """Joint states of ``joints`` and the contacts of hand ``body`` in ``world``."""

    def __init__(self, world: World, body: int, joints: Sequence[int]) -> None:
        self.world = world
        self.body = body
        self._joints = list(joints)
        self._states_step = -1
        self._states: dict[int, JointReading] = {}
        self._contacts_step = -1
        self._contacts: dict[int, list[Any]] = {}
        self._blocking_step = -1
        self._blocking: dict[int, bool] = {}

    def joint(self, index: int) -> JointReading:
        if self._states_step != self.world.steps:
            states = self.world.p.getJointStates(self.body, self._joints)
            self._states = {
                j: JointReading(float(s[0]), float(s[1]), float(s[3]))
                for j, s in zip(self._joints, states, strict=True)
            }
            self._states_step = self.world.steps
        return self._states[index]

    def contacts(self, link: int) -> list[Any]:
        """Contact points (pybullet tuples, the hand as body A) of ``link`` with other bodies and
        a normal force above `CONTACT_N`, as of the last physics step."""
        if self._contacts_step != self.world.steps:
            grouped: dict[int, list[Any]] = {}
            for c in self.world.p.getContactPoints(bodyA=self.body):
                if c[2] != self.body and c[9] > CONTACT_N:
                    grouped.setdefault(int(c[3]), []).append(c)
            self._contacts = grouped
            self._contacts_step = self.world.steps
        return self._contacts.get(link, [])

    def normal_force_n(self, link: int) -> float:
        return float(sum(c[9] for c in self.contacts(link)))

    def blocking(self, link: int) -> bool:
        """Whether a contact of ``link`` pushes against its closing (its normal opposes the way
        the contact point moves when the link's joint closes), as of the last physics step."""
        if self._blocking_step != self.world.steps:
            self._blocking.clear()
            self._blocking_step = self.world.steps
        known = self._blocking.get(link)
        if known is not None:
            return known
        found = False
        contacts = self.contacts(link)
        if contacts:
            state = self.world.p.getLinkState(self.body, link)
            ox, oy, oz = state[4]
            m = self.world.p.getMatrixFromQuaternion(state[5])
            ax, ay, az = m[0], m[3], m[6]  # the joint axis: the link frame's x, in the world
            for c in contacts:
                rx, ry, rz = c[5][0] - ox, c[5][1] - oy, c[5][2] - oz
                nx, ny, nz = c[7]  # from the object into the hand
                closing_dot_n = (
                    (ay * rz - az * ry) * nx + (az * rx - ax * rz) * ny + (ax * ry - ay * rx) * nz
                )
                if closing_dot_n < 0.0:
                    found = True
                    break
        self._blocking[link] = found
        return found
