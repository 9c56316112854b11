"""Lock-step runs: one simulated clock over the world's step (ARCHITECTURE.md "Seams").

`LockstepRig` builds a world from a scene, the devices its hand feeds (the real firmware), and
publishes each on an in-process ``graspio://`` port on one `SimulatedClock`. The world steps on
every advance of that clock, and before each physics step every device is advanced to the
step's time, so the firmware samples the world and commands its motors at the step's rate.
Drivers opened on the rig's URLs with the rig's clock then run unchanged, single-threaded, as
fast as the machine allows and deterministically for a given scene and seed.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import TracebackType
from typing import Self

from graspio.emulators.clock import SimulatedClock
from graspio.emulators.device import ByteDevice
from graspio.emulators.hosts.inprocess import publish, register_url_scheme, unpublish, url_for
from graspio.emulators.world.build import BuiltWorld, build_world
from graspio.emulators.world.objects import ObjectSpec
from graspio.emulators.world.scene import Scene
from graspio.tools.sim_arm import SimArm
from graspio.tools.world_devices import build_device

START_S = 1000.0
"""Simulated host time at which a rig's world and devices start."""

_names = itertools.count()


@dataclass
class LockstepRig:
    built: BuiltWorld
    clock: SimulatedClock
    devices: dict[str, ByteDevice]
    urls: dict[str, str]
    _published: list[str] = field(default_factory=list)

    def url(self, device: str) -> str:
        return self.urls[device]

    def arm(self) -> SimArm:
        hand = self.built.hand
        if hand is None:
            raise ValueError("the rig's scene has no hand on a wrist")
        return SimArm(hand.wrist, self.clock)

    def close(self) -> None:
        for name in self._published:
            unpublish(name)
        self._published.clear()
        self.built.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def lockstep_rig(
    scene: Scene,
    *,
    devices: Iterable[str] | None = None,
    objects: Iterable[str] | None = None,
    replace: Mapping[str, ObjectSpec] | None = None,
    timing: str = "reference",
    seed: int | None = None,
) -> LockstepRig:
    """A rig for ``scene``'s hand and ``devices`` (all it feeds by default)."""
    register_url_scheme()
    built = build_world(scene, objects=objects, replace=replace, start_s=START_S)
    try:
        clock = SimulatedClock(built.world.t_s)
        names = tuple(devices) if devices is not None else built.devices()
        run_seed = scene.seed if seed is None else seed
        rig = LockstepRig(built, clock, {}, {})
        for i, device in enumerate(names):
            rig.devices[device] = build_device(
                device,
                built.plant(device),
                scene.device_options(device),
                timing=timing,
                start_s=clock.now(),
                seed=run_seed + i,
            )
        world = built.world

        def advance_devices(t_s: float, dt_s: float) -> None:
            for dev in rig.devices.values():
                dev.advance_to(t_s)

        world.add_step_hook(advance_devices, first=True)
        world.attach(clock)
        for device, dev in rig.devices.items():
            name = f"lockstep-{os.getpid()}-{next(_names)}-{device}"
            publish(name, dev, clock=clock)
            rig._published.append(name)
            rig.urls[device] = url_for(name)
        return rig
    except BaseException:
        built.close()
        raise
