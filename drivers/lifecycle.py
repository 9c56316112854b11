"""The one lifecycle every driver and the simulated arm follow, and its refusals.

open -> configure -> activate -> deactivate -> close (`LifecycleState`). Each device holds a
`LifecycleMachine`: it keeps the state, allows only the transitions in `TRANSITIONS`, and words
every refusal the same way, so one misuse raises the same error with the same message pattern
on a gripper, a hand, a sensor board or the arm:

- a step out of order: `LifecycleError` "<device> cannot go from <state> to <state>; the order
  is open, configure, activate, deactivate, close";
- a call on a closed device: `LifecycleError` "<device> is closed: call open() before <action>";
- a call needing other states: `LifecycleError` "<device> is <state>: <action> needs it <a or b>";
- a motion on a device not activated: `NotActiveError` "<device> is <state>: call activate()
  before <action>".

The machine does no I/O: a driver sends what a step needs, then calls `advance`, so a step
whose I/O fails leaves the state where it was.
"""

from __future__ import annotations

from collections.abc import Mapping

from graspio.drivers.errors import LifecycleError, NotActiveError
from graspio.drivers.interfaces import LifecycleState

CLOSED, OPEN, CONFIGURED, ACTIVE = (
    LifecycleState.CLOSED,
    LifecycleState.OPEN,
    LifecycleState.CONFIGURED,
    LifecycleState.ACTIVE,
)

ORDER = "open, configure, activate, deactivate, close"

TRANSITIONS: Mapping[LifecycleState, frozenset[LifecycleState]] = {
    CLOSED: frozenset({OPEN, CLOSED}),
    OPEN: frozenset({CONFIGURED, CLOSED}),
    # Configuring again is allowed (new settings); back to OPEN is a device that lost its
    # configuration under us (a brown-out the driver saw), never a caller's step.
    CONFIGURED: frozenset({CONFIGURED, ACTIVE, OPEN, CLOSED}),
    # Activating an active device again is allowed (a reset or a recovery re-runs it).
    ACTIVE: frozenset({ACTIVE, CONFIGURED, OPEN, CLOSED}),
}
"""From each state, the states a device may go to. Close is allowed from everywhere."""


class LifecycleMachine:
    """The lifecycle state of one device, named ``device`` in every refusal ("gripper 9")."""

    def __init__(self, device: str) -> None:
        self.device = device
        self._state = CLOSED

    @property
    def state(self) -> LifecycleState:
        return self._state

    def is_(self, *states: LifecycleState) -> bool:
        return self._state in states

    def can_advance(self, to: LifecycleState) -> bool:
        return to in TRANSITIONS[self._state]

    def check_advance(self, to: LifecycleState) -> None:
        """Raise `LifecycleError` if ``to`` may not follow the present state (before any I/O)."""
        if not self.can_advance(to):
            raise LifecycleError(
                f"{self.device} cannot go from {self._state.value} to {to.value}; "
                f"the order is {ORDER}"
            )

    def advance(self, to: LifecycleState) -> None:
        """Go to ``to``; `LifecycleError` if the table does not allow it."""
        self.check_advance(to)
        self._state = to

    def require(self, *states: LifecycleState, action: str) -> None:
        """Raise `LifecycleError` unless the state is one of ``states``."""
        if self._state in states:
            return
        if self._state is CLOSED:
            self.require_open(action)
        wanted = " or ".join(s.value for s in states)
        raise LifecycleError(f"{self.device} is {self._state.value}: {action} needs it {wanted}")

    def require_open(self, action: str) -> None:
        """Raise `LifecycleError` if the device is closed."""
        if self._state is CLOSED:
            raise LifecycleError(f"{self.device} is closed: call open() before {action}")

    def require_active(self, action: str) -> None:
        """Raise `NotActiveError` unless the device is activated."""
        if self._state is not ACTIVE:
            raise NotActiveError(
                f"{self.device} is {self._state.value}: call activate() before {action}"
            )
