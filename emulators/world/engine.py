"""The physics world: one pybullet client stepped at a fixed rate, and what runs before each step.

A `World` owns a DIRECT pybullet connection (no GUI, CI-safe; several worlds may live in one
process, one per client id). Time only moves when someone calls `advance_to`: a daemon's loop with
the wall clock, or a `SimulatedClock` listener in lock-step runs (`attach`). Each step first runs
the registered controllers (motors, the wrist's trajectory) with the step's time, then steps
physics. Sensors are not sampled here: each device's plant reads the world when its firmware
samples, at the device's own rate (sim-pybullet.md §2.1).

Every pybullet call on a world must come from one thread (ARCHITECTURE.md "Seams": the arm).
`deterministicOverlappingPairs` is on, so a world built the same way and driven by the same
commands replays the same trace (sim-pybullet.md §2.6).
"""

from __future__ import annotations

import functools
import inspect
import math
import os as _os
import sys as _sys
from collections.abc import Callable
from dataclasses import dataclass
from types import TracebackType
from typing import Any, Self

from graspio.emulators.clock import SimulatedClock

# pybullet's C extension prints "pybullet build time: ..." to fd 2 when it loads: stderr is for
# graspio's own messages, so fd 2 points at /dev/null for the import and is put back after it,
# also when the import fails (the error is then raised with stderr restored).
_sys.stderr.flush()
_saved_stderr = _os.dup(2)
try:
    _null = _os.open(_os.devnull, _os.O_WRONLY)
    try:
        _os.dup2(_null, 2)
    finally:
        _os.close(_null)
    import pybullet
finally:
    _os.dup2(_saved_stderr, 2)
    _os.close(_saved_stderr)

PHYSICS_HZ = 240
"""Fixed step rate: the Robotiq's 200 Hz and the pucks' rates are sampled from it; pybullet's own
default (sim-pybullet.md §2.4)."""

StepHook = Callable[[float, float], None]
"""Called before each physics step with (time at the start of the step in s, step in s)."""

GROUP_STATIC = 1 << 1
GROUP_OBJECT = 1 << 2
GROUP_HAND = 1 << 3
GROUP_ALL = 0xFFFF
"""Collision groups: sensor rays use `GROUP_OBJECT | GROUP_STATIC` masks so a fingertip never
sees its own hand."""


@dataclass(frozen=True, slots=True)
class Surface:
    """What a sensor sees of a body: diffuse IR reflectivity (0..1) and a name for reports."""

    name: str
    reflectivity: float = 0.5
    transmissive: bool = False


@dataclass
class WorldConfig:
    physics_hz: int = PHYSICS_HZ
    solver_iterations: int = 50
    gravity_m_s2: float = 9.81


class Physics:
    """One pybullet client: ``physics.stepSimulation()`` calls pybullet with this client's id.

    Like pybullet_utils' BulletClient, but it binds each function once (not on every call) and
    connects without options (BulletClient's empty options string makes pybullet print to
    stdout, which would break a daemon whose first line must be its port path)."""

    def __init__(self) -> None:
        self.client_id = int(pybullet.connect(pybullet.DIRECT))
        if self.client_id < 0:
            raise RuntimeError("pybullet could not start a DIRECT physics server")

    def __getattr__(self, name: str) -> Any:
        attribute = getattr(pybullet, name)
        if inspect.isbuiltin(attribute):
            attribute = functools.partial(attribute, physicsClientId=self.client_id)
        self.__dict__[name] = attribute
        return attribute


class World:
    """A pybullet world stepped at ``config.physics_hz``; ``t_s`` is its time in seconds."""

    def __init__(self, config: WorldConfig | None = None, *, start_s: float = 0.0) -> None:
        self.config = config or WorldConfig()
        if self.config.physics_hz <= 0:
            raise ValueError(f"physics_hz {self.config.physics_hz} must be positive")
        self.dt_s = 1.0 / self.config.physics_hz
        self.p = Physics()  # world.p.stepSimulation() and so on, on this world's client
        self.p.setPhysicsEngineParameter(
            fixedTimeStep=self.dt_s,
            numSolverIterations=self.config.solver_iterations,
            deterministicOverlappingPairs=1,
        )
        self.p.setGravity(0.0, 0.0, -self.config.gravity_m_s2)
        self._steps = 0
        self._start_s = float(start_s)
        self._hooks: list[StepHook] = []
        self.surfaces: dict[int, Surface] = {}
        self.names: dict[str, int] = {}
        self._clock: SimulatedClock | None = None
        self._closed = False

    # -- time -------------------------------------------------------------------------------

    @property
    def t_s(self) -> float:
        return self._start_s + self._steps * self.dt_s

    @property
    def steps(self) -> int:
        return self._steps

    def add_step_hook(self, hook: StepHook, *, first: bool = False) -> None:
        """Run ``hook`` before every step; ``first`` puts it ahead of those already there (the
        devices' firmware, so motors get this step's commands)."""
        if first:
            self._hooks.insert(0, hook)
        else:
            self._hooks.append(hook)

    def remove_step_hook(self, hook: StepHook) -> None:
        self._hooks.remove(hook)

    def step(self) -> None:
        """One physics step: the hooks, then pybullet."""
        if self._closed:
            raise RuntimeError("the world is closed")
        t = self.t_s
        for hook in self._hooks:
            hook(t, self.dt_s)
        self.p.stepSimulation()
        self._steps += 1

    def advance_to(self, t_s: float) -> int:
        """Step until the world's time reaches ``t_s`` (within half a step); returns the steps
        taken. Never goes backwards."""
        target = math.floor((t_s - self._start_s) / self.dt_s + 0.5)
        n = 0
        while self._steps < target:
            self.step()
            n += 1
        return n

    def skip_steps(self, steps: int) -> None:
        """Move the world's clock on by ``steps`` without stepping physics (a real-time loop
        that fell behind catches up from the present)."""
        if steps > 0:
            self._start_s += steps * self.dt_s

    def settle(self, seconds: float) -> None:
        """Let the scene come to rest (objects drop onto the table) before anyone looks."""
        self.advance_to(self.t_s + seconds)

    def attach(self, clock: SimulatedClock) -> None:
        """Lock-step: every advance of ``clock`` steps the world to the clock's time."""
        if self._clock is not None:
            raise RuntimeError("the world is already attached to a clock")
        self._clock = clock
        clock.add_listener(self._on_clock)

    def detach(self) -> None:
        if self._clock is not None:
            self._clock.remove_listener(self._on_clock)
            self._clock = None

    def _on_clock(self, t_s: float) -> None:
        self.advance_to(t_s)

    # -- bodies ---------------------------------------------------------------------------------

    def register(self, name: str, body_id: int, surface: Surface | None = None) -> None:
        if name in self.names:
            raise ValueError(f"the world already has a body named {name!r}")
        self.names[name] = body_id
        if surface is not None:
            self.surfaces[body_id] = surface

    def body(self, name: str) -> int:
        try:
            return self.names[name]
        except KeyError:
            known = ", ".join(sorted(self.names)) or "none"
            raise KeyError(f"no body named {name!r} in the world (known: {known})") from None

    def surface_of(self, body_id: int) -> Surface:
        return self.surfaces.get(body_id, Surface("unknown"))

    def position_m(self, name: str) -> tuple[float, float, float]:
        pos, _ = self.p.getBasePositionAndOrientation(self.body(name))
        return float(pos[0]), float(pos[1]), float(pos[2])

    # -- lifetime -------------------------------------------------------------------------------

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self) -> None:
        """Disconnect pybullet. Idempotent."""
        if self._closed:
            return
        self.detach()
        self._closed = True
        self.p.disconnect()

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
