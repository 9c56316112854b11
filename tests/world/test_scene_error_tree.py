"""`SceneError` belongs to graspio's error tree (protocols/errors.py) and is still a ValueError."""

from __future__ import annotations

from pathlib import Path

import pytest
from graspio.emulators.world.scene import SceneError, load_scene
from graspio.protocols.errors import GraspioError


def test_a_bad_scene_is_a_graspio_error_and_a_value_error(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("this is = = not toml\n")
    with pytest.raises(SceneError) as caught:
        load_scene(str(bad))
    assert isinstance(caught.value, GraspioError)
    assert isinstance(caught.value, ValueError)
    with pytest.raises(GraspioError):
        load_scene("no-such-scene")
