"""Scenes: the TOML format refuses what it cannot use, every shipped scene builds, and a world
built twice and driven the same way replays the same trace."""

from __future__ import annotations

from pathlib import Path

import pytest
from graspio.drivers.robotiq import RobotiqGripper
from graspio.emulators.world.build import build_world
from graspio.emulators.world.scene import SCENE_NAMES, SceneError, load_scene, parse_scene
from graspio.tools.lockstep import lockstep_rig

BOX = {
    "name": "box",
    "mass_kg": 0.2,
    "position_mm": [0, 0, 30],
    "part": [{"shape": "box", "size_mm": [40, 40, 60]}],
}


@pytest.mark.parametrize("name", SCENE_NAMES)
def test_every_shipped_scene_builds_with_its_hand_and_devices(name: str) -> None:
    scene = load_scene(name)
    assert scene.hand is not None
    with build_world(scene) as built:
        assert built.hand is not None
        assert built.devices(), f"{name}: the hand feeds no device"
        for device in built.devices():
            assert built.plant(device) is not None
        for obj in scene.objects:
            assert obj.name in built.objects


def test_a_scene_file_loads_by_path(tmp_path: Path) -> None:
    path = tmp_path / "mine.toml"
    path.write_text(
        'name = "mine"\n[table]\n[[object]]\nname = "cup"\nmass_kg = 0.1\n'
        '[[object.part]]\nshape = "cylinder"\nsize_mm = [60, 90]\n',
        encoding="utf-8",
    )
    scene = load_scene(path)
    assert scene.name == "mine"
    assert scene.object("cup").parts[0].size_mm == (60.0, 90.0)


@pytest.mark.parametrize(
    ("data", "says"),
    [
        ({"name": "x", "tabel": {}}, "unknown key"),
        ({"name": "x", "object": [{**BOX, "colour": 1}]}, "unknown key"),
        (
            {"name": "x", "object": [{**BOX, "part": [{"shape": "cone", "size_mm": [1]}]}]},
            "unknown shape",
        ),
        (
            {"name": "x", "object": [{**BOX, "part": [{"shape": "box", "size_mm": [1, 2]}]}]},
            "needs 3 positive sizes",
        ),
        ({"name": "x", "object": [{**BOX, "mass_kg": 0}]}, "must be positive"),
        ({"name": "x", "object": [BOX, BOX]}, "two bodies are named"),
        ({"name": "x", "hand": {"position_mm": [0, 0, 1]}}, "needs a model"),
        ({"name": "x", "table": {}, "workbench": {}}, "not both"),
        ({"name": "x", "wire": [{"segments": 1}]}, ">= 2 segments"),
    ],
)
def test_bad_scenes_raise_scene_errors_that_say_why(data: dict[str, object], says: str) -> None:
    with pytest.raises(SceneError, match=says):
        parse_scene(data)


def test_unknown_names_and_files_are_scene_errors(tmp_path: Path) -> None:
    with pytest.raises(SceneError, match="unknown scene"):
        load_scene("paper999")
    with pytest.raises(SceneError, match="cannot read"):
        load_scene(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [", encoding="utf-8")
    with pytest.raises(SceneError, match="not valid TOML"):
        load_scene(bad)


def test_an_unknown_hand_model_is_refused() -> None:
    scene = parse_scene({"name": "x", "hand": {"model": "5-finger-dream"}})
    with pytest.raises(SceneError, match="unknown hand model"):
        build_world(scene)


def _trace(seed_scene: dict[str, object]) -> list[tuple[float, ...]]:
    scene = parse_scene(seed_scene)
    with build_world(scene) as built:
        hand = built.hand
        assert hand is not None
        trace = []
        built.world.advance_to(built.world.t_s + 0.2)
        hand.command(0.0, 60.0)  # type: ignore[attr-defined]
        for _ in range(120):
            built.world.step()
            trace.append((*built.world.position_m("box"), hand.opening_mm()))  # type: ignore[attr-defined]
        return trace


def test_same_scene_same_commands_same_trace() -> None:
    data = {
        "name": "d",
        "table": {},
        "object": [BOX],
        "hand": {"model": "2f-85", "position_mm": [0, 0, 40], "rpy_deg": [180, 0, 0]},
    }
    assert _trace(data) == _trace(data)


def test_2f85_hand_options_set_the_pads_and_unknown_ones_are_refused() -> None:
    hand = {"model": "2f-85", "position_mm": [0, 0, 40], "rpy_deg": [180, 0, 0]}
    good = parse_scene({"name": "o", "hand": {**hand, "options": {"pad_shear_strength_kpa": 10}}})
    with build_world(good) as built:
        assert built.plant("tactile-pads").grip.tau_n_mm2 == pytest.approx(0.010)
    for options, says in (
        ({"pad_colour": 1}, "unknown pad_colour"),
        ({"pad_compliance_mm": -1}, "compliance must be positive"),
    ):
        bad = parse_scene({"name": "o", "hand": {**hand, "options": options}})
        with pytest.raises(SceneError, match=says):
            build_world(bad)


def test_the_pads_grip_bound_acts_without_their_controller() -> None:
    # Only the gripper is emulated: the pads are still part of the fingers (robotiq_2f85.py).
    scene = parse_scene(
        {
            "name": "g",
            "table": {},
            "object": [BOX],
            "hand": {"model": "2f-85", "position_mm": [0, 0, 40], "rpy_deg": [180, 0, 0]},
        }
    )
    with lockstep_rig(scene, devices=("robotiq",)) as rig:
        gripper = RobotiqGripper(rig.url("robotiq"), clock=rig.clock)
        gripper.open()
        gripper.activate()
        gripper.close_jaws(50.0, 235.0)
        rig.clock.sleep(0.2)
        hand = rig.built.hand
        assert hand is not None and hand.squeezing  # type: ignore[attr-defined]
        assert hand.grip_limit_n is not None  # type: ignore[attr-defined]
        assert hand.grip_limit_n < 235.0  # type: ignore[attr-defined]
        gripper.close()
