"""A scene past its stated limits is refused before anything is built, naming key, value and
limit; a world build stops when cancelled and leaves no pybullet client connected."""

from __future__ import annotations

import math
import threading
import time
from pathlib import Path
from typing import Any

import pybullet
import pytest
from graspio.emulators.world import build as build_module
from graspio.emulators.world.build import BuildCancelled, build_world
from graspio.emulators.world.objects import ObjectSpec, Part
from graspio.emulators.world.scene import SceneError, load_scene, parse_scene
from graspio.emulators.world.scene_limits import (
    MAX_BODIES,
    MAX_OBJECTS,
    MAX_WIRE_LENGTH_MM,
    MAX_WIRE_SEGMENTS,
)


def _ball(i: int, **overrides: Any) -> dict[str, Any]:
    raw: dict[str, Any] = {
        "name": f"ball{i}",
        "mass_kg": 0.05,
        "position_mm": [(i % 10) * 50 - 225, (i // 10) * 50 - 225, 30],  # a grid, 50 mm apart
        "part": [{"shape": "sphere", "size_mm": [40]}],
    }
    raw.update(overrides)
    return raw


def _wire(i: int, **overrides: Any) -> dict[str, Any]:
    raw: dict[str, Any] = {"name": f"wire{i}", "length_mm": 300, "segments": 20}
    raw.update(overrides)
    return raw


@pytest.mark.parametrize(
    ("data", "words"),
    [
        ({"object": [_ball(0, mass_kg=math.nan)]}, ["'ball0'", "mass_kg = nan", "finite"]),
        (
            {"object": [_ball(0, position_mm=[0, math.inf, 30])]},
            ["'ball0'", "position_mm[y] = inf", "finite"],
        ),
        ({"object": [_ball(0, mass_kg=-1.0)]}, ["'ball0'", "mass_kg = -1.0 must be positive"]),
        ({"object": [_ball(0, friction=math.nan)]}, ["friction = nan"]),
        ({"object": [_ball(0, reflectivity=1.5)]}, ["reflectivity = 1.5", "[0, 1]"]),
        (
            {"object": [_ball(0, part=[{"shape": "sphere", "size_mm": [math.inf]}])]},
            ["part 0 size_mm[0] = inf"],
        ),
        (
            {"object": [_ball(i) for i in range(MAX_OBJECTS + 1)]},
            [f"{MAX_OBJECTS + 1} objects", f"limit of {MAX_OBJECTS}"],
        ),
        (
            {"wire": [_wire(0, length_mm=2_000_000)]},
            ["'wire0'", "length_mm = 2000000.0", f"{MAX_WIRE_LENGTH_MM:g}"],
        ),
        (
            {"wire": [_wire(0, segments=MAX_WIRE_SEGMENTS + 1)]},
            [f"segments = {MAX_WIRE_SEGMENTS + 1}", f"2..{MAX_WIRE_SEGMENTS}"],
        ),
        (
            {
                "object": [_ball(i) for i in range(MAX_OBJECTS)],
                "wire": [_wire(i, segments=MAX_WIRE_SEGMENTS) for i in range(3)],
            },
            [f"{MAX_OBJECTS + 3 * MAX_WIRE_SEGMENTS} bodies", f"limit of {MAX_BODIES}"],
        ),
        ({"wire": [_wire(0, mass_kg=math.nan)]}, ["mass_kg = nan"]),
        ({"hand": {"model": "2f-85", "position_mm": [0, 0, math.inf]}}, ["position_mm[z] = inf"]),
        ({"table": {"size_mm": [800, 600, math.nan]}}, ["size_mm[2] = nan"]),
    ],
)
def test_a_scene_past_a_limit_is_refused_with_key_value_and_limit(
    data: dict[str, Any], words: list[str]
) -> None:
    with pytest.raises(SceneError) as refused:
        parse_scene({"name": "hostile", **data}, source="hostile.toml")
    for word in words:
        assert word in str(refused.value)


def test_a_nan_in_a_scene_file_is_refused_when_loaded(tmp_path: Path) -> None:
    path = tmp_path / "nan.toml"
    path.write_text(
        'name = "nan"\n[[object]]\nname = "cup"\nmass_kg = nan\n'
        '[[object.part]]\nshape = "cylinder"\nsize_mm = [60, 90]\n',
        encoding="utf-8",
    )
    with pytest.raises(SceneError, match=r"'cup': mass_kg = nan must be finite"):
        load_scene(path)


def test_build_refuses_a_hostile_replacement_before_pybullet_connects(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def no_world(*args: object, **kwargs: object) -> None:
        raise AssertionError("the world was built")

    monkeypatch.setattr(build_module, "World", no_world)
    scene = parse_scene({"name": "one", "object": [_ball(0)]})
    bad = ObjectSpec("ball0", (Part("sphere", (40.0,)),), mass_kg=math.inf)
    with pytest.raises(SceneError, match="mass_kg = inf"):
        build_world(scene, replace={"ball0": bad})


def _connected() -> set[int]:
    return {i for i in range(64) if pybullet.getConnectionInfo(physicsClientId=i)["isConnected"]}


def test_free_objects_that_start_inside_each_other_are_refused() -> None:
    # 100 balls at one point made pybullet's first step take 10 s, in which no signal is served.
    with pytest.raises(SceneError, match=r"'ball0' and 'ball1' start inside each other"):
        parse_scene(
            {"object": [_ball(0, position_mm=[0, 0, 30]), _ball(1, position_mm=[3, 0, 30])]}
        )
    # Touching, stacked, or fixed inside a fixed one is fine.
    parse_scene({"object": [_ball(0, position_mm=[0, 0, 30]), _ball(1, position_mm=[0, 0, 70])]})
    fixed = {"fixed": True, "mass_kg": 0, "position_mm": [0, 0, 30]}
    parse_scene({"object": [_ball(0, **fixed), _ball(1, **fixed)]})


def test_every_legal_scene_at_the_limits_parses() -> None:
    wires = [_wire(i, segments=MAX_WIRE_SEGMENTS) for i in range(2)]
    wires[0]["length_mm"] = MAX_WIRE_LENGTH_MM
    scene = parse_scene({"object": [_ball(i) for i in range(MAX_OBJECTS)], "wire": wires})
    assert len(scene.objects) + sum(w.segments for w in scene.wires) == MAX_BODIES


@pytest.mark.parametrize("as_event", [True, False])
def test_a_cancelled_build_stops_soon_and_leaves_no_pybullet_client(as_event: bool) -> None:
    # A hundred balls and two long wires at the limits: slow to build and to settle, yet legal.
    data = {
        "object": [_ball(i) for i in range(MAX_OBJECTS)],
        "wire": [_wire(i, segments=MAX_WIRE_SEGMENTS, length_mm=1500) for i in range(2)],
    }
    scene = parse_scene({"name": "large", **data})
    before = _connected()
    stop = threading.Event()
    fired: list[float] = []

    def cancel() -> bool:
        if not fired and time.monotonic() - started >= 0.2:
            fired.append(time.monotonic())
            stop.set()
        return stop.is_set()

    timer = None
    if as_event:  # the CLI's way: a signal handler sets the Event on another stack
        timer = threading.Timer(0.2, lambda: (fired.append(time.monotonic()), stop.set()))
    started = time.monotonic()
    if timer is not None:
        timer.start()
    try:
        with pytest.raises(BuildCancelled):
            build_world(scene, settle_s=30.0, cancel=stop if as_event else cancel)
    finally:
        if timer is not None:
            timer.cancel()
            timer.join()
    assert fired, "the build ended before the cancel was set"
    assert time.monotonic() - fired[0] < 1.0  # generous: one slice of work is milliseconds
    assert _connected() == before
