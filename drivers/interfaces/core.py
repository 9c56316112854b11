"""Clocks, the lifecycle and device faults: the seams every driver shares."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from typing import Protocol, runtime_checkable


@runtime_checkable
class Clock(Protocol):
    """Monotonic time and sleeping, injected into drivers (real or simulated)."""

    def now(self) -> float:
        """Seconds on a monotonic clock."""
        ...

    def sleep(self, seconds: float) -> None:
        """Let ``seconds`` pass (on a simulated clock: advance simulated time)."""
        ...


class LifecycleState(Enum):
    CLOSED = "closed"
    OPEN = "open"
    CONFIGURED = "configured"
    ACTIVE = "active"


class Lifecycle(Protocol):
    """open -> configure -> activate -> deactivate -> close."""

    @property
    def lifecycle_state(self) -> LifecycleState: ...

    # Each step may return what a device reports on it (a status snapshot); callers written
    # against the Protocol use none of it.
    def open(self) -> object: ...

    def configure(self) -> object: ...

    def activate(self) -> object: ...

    def deactivate(self) -> object: ...

    def close(self) -> object: ...


@dataclass(frozen=True, slots=True)
class FaultInfo:
    """A device fault: the device's own code and name, and what it means."""

    code: int
    name: str
    meaning: str
    major: bool
    """A major fault latches until the device is reset and reactivated."""
