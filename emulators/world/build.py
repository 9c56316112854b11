"""Build a `World` from a `Scene`: the table, the objects, the wires and the hand on its wrist.

A build checks the scene's limits (`scene_limits`) before it connects pybullet, and can be
cancelled: ``cancel`` (a `threading.Event` or a callable returning True) is looked at before
every body, every wire segment, the hand, and every `SETTLE_SLICE_S` of settling; once set,
the world is closed (pybullet disconnected) and `BuildCancelledError` raised, so a CLI that sets
an Event from its SIGINT/SIGTERM handler ends a build within one slice of work.
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

from graspio.emulators.world.engine import GROUP_ALL, GROUP_STATIC, Surface, World, WorldConfig
from graspio.emulators.world.hands import HandModel, build_hand
from graspio.emulators.world.objects import ObjectSpec, spawn
from graspio.emulators.world.scene import Scene, SceneError, TableSpec
from graspio.emulators.world.scene_limits import check_object, check_scene
from graspio.protocols.errors import GraspioError

SETTLE_S = 0.25
"""Time given to objects to come to rest on the table before a run starts."""
SETTLE_SLICE_S = 0.01
"""Settling runs in slices this long (s of world time) with a cancel check between them."""

Cancel = Callable[[], bool] | threading.Event
"""What `build_world` polls to learn it should stop: an Event, or a callable true when set."""


class BuildCancelledError(GraspioError):
    """A world build stopped because its caller cancelled it (a signal); nothing was left
    connected."""


BuildCancelled = BuildCancelledError  # the name the CLI's brief uses


def _checker(cancel: Cancel | None) -> Callable[[], None]:
    if cancel is None:
        return lambda: None
    is_set = cancel.is_set if isinstance(cancel, threading.Event) else cancel

    def check() -> None:
        if is_set():
            raise BuildCancelledError("the world build was cancelled")

    return check


@dataclass
class BuiltWorld:
    """A world made from ``scene``: its bodies by name and the hand (None if the scene has
    none). Close it (or use it as a context manager) to disconnect pybullet."""

    scene: Scene
    world: World
    hand: HandModel | None
    objects: dict[str, int] = field(default_factory=dict)
    wires: dict[str, list[int]] = field(default_factory=dict)

    def plant(self, device: str) -> Any:
        """The plant feeding ``device``, with the scene's options for it."""
        if self.hand is None:
            raise SceneError(f"scene {self.scene.name!r} has no hand to feed {device!r}")
        return self.hand.plant(device, self.scene.device_options(device))

    def devices(self) -> tuple[str, ...]:
        return () if self.hand is None else self.hand.devices()

    def close(self) -> None:
        self.world.close()

    def __enter__(self) -> BuiltWorld:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


FLOOR_Z_M = -0.75
"""The room's floor under the table: what drops off the table lands somewhere."""


def spawn_floor(world: World) -> int:
    p = world.p
    shape = p.createCollisionShape(p.GEOM_PLANE)
    body = int(p.createMultiBody(0.0, shape, -1, basePosition=[0, 0, FLOOR_Z_M]))
    p.setCollisionFilterGroupMask(body, -1, GROUP_STATIC, GROUP_ALL)
    world.register("floor", body, Surface("floor", 0.3))
    return body


def spawn_table(world: World, table: TableSpec) -> int:
    p = world.p
    half = [v / 2000.0 for v in table.size_mm]
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half)
    visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=[0.55, 0.4, 0.3, 1])
    body = int(p.createMultiBody(0.0, shape, visual, basePosition=[0, 0, -half[2]]))
    p.changeDynamics(body, -1, lateralFriction=table.friction, restitution=0.0)
    p.setCollisionFilterGroupMask(body, -1, GROUP_STATIC, GROUP_ALL)
    world.register("table", body, Surface(table.material, table.reflectivity))
    return body


def build_world(
    scene: Scene,
    *,
    objects: Iterable[str] | None = None,
    replace: Mapping[str, ObjectSpec] | None = None,
    config: WorldConfig | None = None,
    start_s: float = 0.0,
    settle_s: float = SETTLE_S,
    cancel: Cancel | None = None,
) -> BuiltWorld:
    """Build ``scene``. ``objects`` keeps only the named objects (all by default); ``replace``
    swaps in moved or changed copies by name (an experiment's trial pose). ``cancel`` stops the
    build with `BuildCancelledError` (the world closed first); a scene past its limits raises
    `SceneError` before pybullet is touched."""
    check_scene(scene)
    for name, spec in (replace or {}).items():
        check_object(spec, f"{scene.source or scene.name} replacement {name!r}")
    check = _checker(cancel)
    check()
    world = World(config, start_s=start_s)
    try:
        built = BuiltWorld(scene, world, None)
        spawn_floor(world)
        if scene.table is not None:
            spawn_table(world, scene.table)
        keep = None if objects is None else set(objects)
        for spec in scene.objects:
            if keep is not None and spec.name not in keep:
                continue
            check()
            chosen = (replace or {}).get(spec.name, spec)
            built.objects[spec.name] = spawn(world, chosen)
        if scene.wires:
            from graspio.emulators.world.wires import spawn_wire  # noqa: PLC0415 (only with wires)

            for wire in scene.wires:
                built.wires[wire.name] = spawn_wire(world, wire, between=check)
        check()
        if scene.hand is not None:
            built.hand = build_hand(world, scene.hand)
        _settle(world, settle_s, check)
        return built
    except BaseException:
        world.close()
        raise


def _settle(world: World, settle_s: float, check: Callable[[], None]) -> None:
    """`World.settle` in slices, looking at ``check`` between them."""
    end_s = world.t_s + max(settle_s, 0.0)
    while world.t_s < end_s - world.dt_s / 2:
        check()
        world.advance_to(min(world.t_s + SETTLE_SLICE_S, end_s))
