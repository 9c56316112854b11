"""Scenes from a small declarative TOML file, and the named scenes graspio ships.

A scene names a table (or workbench), the hand on the wrist, the objects, wires, and options for
the devices the world feeds. Lengths are mm, angles degrees, masses kg. World z = 0 is the table's
top surface. Example::

    name = "my-scene"
    seed = 0
    [table]
    size_mm = [800, 600, 40]
    [hand]
    model = "2f-85"                 # see graspio.emulators.world.hands.HAND_MODELS
    position_mm = [0, 0, 250]       # the tool frame's origin
    rpy_deg = [180, 0, 0]           # tool +z pointing down at the table
    [[object]]
    name = "box"
    mass_kg = 0.2
    position_mm = [0, 0, 30]
    [[object.part]]
    shape = "box"
    size_mm = [50, 50, 60]
    [devices.tactile-pads]
    rate_hz = 50

`load_scene` takes a shipped scene's name (`SCENE_NAMES`) or a path to a ``.toml`` file.

Every scene is checked against stated limits before anything is built
(`graspio.emulators.world.scene_limits`): at most 100 objects of at most 16 parts, 10 wires,
500 bodies (objects + wire segments); wires up to 2000 mm long in 2..200 segments, 50 mm thick,
lifted up to 1000 mm; sizes in (0, 5000] mm; positions finite within +-5000 mm; angles finite;
masses finite, objects in (0, 100] kg (0 when fixed), wires in (0, 10] kg; frictions in [0, 10];
reflectivity and colour in [0, 1]. A scene past one raises `SceneError` naming the key, its
value and the limit.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from graspio.emulators.world.objects import ObjectSpec, Part
from graspio.protocols.errors import GraspioError

SCENE_NAMES = ("paper000", "paper002-bench", "paper002-lifted", "paper003", "calibration-card")


class SceneError(GraspioError, ValueError):
    """A scene file that cannot be used: unknown name, bad TOML, a missing or wrong field, a
    value past the scene's limits. In graspio's error tree, and still a ValueError (a bad
    argument) for callers that catch that."""


@dataclass(frozen=True, slots=True)
class TableSpec:
    size_mm: tuple[float, float, float] = (800.0, 600.0, 40.0)
    friction: float = 0.6
    reflectivity: float = 0.35
    material: str = "table"


@dataclass(frozen=True, slots=True)
class HandSpec:
    model: str
    position_mm: tuple[float, float, float] = (0.0, 0.0, 300.0)
    rpy_deg: tuple[float, float, float] = (180.0, 0.0, 0.0)
    options: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class WireSpec:
    """A wire as a chain of capsules: ``start_mm`` of its first end, heading ``yaw_deg`` in the
    table plane; ``lifted_mm`` raises it on two supports at its ends (paper 002: 32 mm)."""

    name: str
    length_mm: float = 300.0
    diameter_mm: float = 2.0
    segments: int = 30
    start_mm: tuple[float, float, float] = (-150.0, 0.0, 0.0)
    yaw_deg: float = 0.0
    mass_kg: float = 0.01
    lifted_mm: float = 0.0
    friction: float = 0.8
    reflectivity: float = 0.1
    material: str = "wire"


@dataclass(frozen=True, slots=True)
class Scene:
    name: str
    description: str = ""
    seed: int = 0
    table: TableSpec | None = TableSpec()
    hand: HandSpec | None = None
    objects: tuple[ObjectSpec, ...] = ()
    wires: tuple[WireSpec, ...] = ()
    devices: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    source: str = ""

    def object(self, name: str) -> ObjectSpec:
        for obj in self.objects:
            if obj.name == name:
                return obj
        raise SceneError(f"scene {self.name!r} has no object {name!r}")

    def device_options(self, device: str) -> Mapping[str, Any]:
        return self.devices.get(device, {})


def load_scene(name_or_path: str | Path) -> Scene:
    """A shipped scene by name, or a scene file by path."""
    text, source = _scene_text(name_or_path)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise SceneError(f"{source}: not valid TOML: {err}") from err
    return parse_scene(data, source=source)


def _scene_text(name_or_path: str | Path) -> tuple[str, str]:
    candidate = Path(name_or_path)
    if isinstance(name_or_path, Path) or candidate.suffix == ".toml" or "/" in str(name_or_path):
        try:
            return candidate.read_text(encoding="utf-8"), str(candidate)
        except OSError as err:
            raise SceneError(f"cannot read scene file {candidate}: {err.strerror}") from err
    name = str(name_or_path)
    if name not in SCENE_NAMES:
        raise SceneError(
            f"unknown scene {name!r}; shipped scenes: {', '.join(SCENE_NAMES)} (or a .toml path)"
        )
    ref = resources.files("graspio.emulators.world.scenes").joinpath(f"{name}.toml")
    try:
        return ref.read_text(encoding="utf-8"), f"scene {name}"
    except OSError as err:  # a broken install: the package data is missing
        raise SceneError(f"shipped scene {name!r} is missing from the installation") from err


def _triple(value: Any, what: str) -> tuple[float, float, float]:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise SceneError(f"{what} needs three numbers, got {value!r}")
    try:
        a, b, c = (float(v) for v in value)
    except (TypeError, ValueError) as err:
        raise SceneError(f"{what} needs three numbers, got {value!r}") from err
    return a, b, c


def _table(raw: Mapping[str, Any], source: str) -> TableSpec:
    _only(raw, {"size_mm", "friction", "reflectivity", "material"}, f"{source} [table]")
    return TableSpec(
        size_mm=_triple(raw.get("size_mm", [800, 600, 40]), f"{source} table.size_mm"),
        friction=float(raw.get("friction", 0.6)),
        reflectivity=float(raw.get("reflectivity", 0.35)),
        material=str(raw.get("material", "table")),
    )


def _part(raw: Mapping[str, Any], what: str) -> Part:
    _only(raw, {"shape", "size_mm", "offset_mm", "rpy_deg"}, what)
    try:
        return Part(
            shape=str(raw["shape"]),
            size_mm=tuple(float(v) for v in raw["size_mm"]),
            offset_mm=_triple(raw.get("offset_mm", [0, 0, 0]), f"{what}.offset_mm"),
            rpy_deg=_triple(raw.get("rpy_deg", [0, 0, 0]), f"{what}.rpy_deg"),
        )
    except KeyError as err:
        raise SceneError(f"{what} needs {err.args[0]!r}") from None
    except (TypeError, ValueError) as err:
        raise SceneError(f"{what}: {err}") from err


_OBJECT_KEYS = {
    "name",
    "part",
    "mass_kg",
    "position_mm",
    "rpy_deg",
    "friction",
    "spinning_friction",
    "rolling_friction",
    "reflectivity",
    "transmissive",
    "material",
    "fixed",
    "color",
    "extra",
}


def _object(raw: Mapping[str, Any], source: str, index: int) -> ObjectSpec:
    name = str(raw.get("name", f"object{index}"))
    what = f"{source} object {name!r}"
    _only(raw, _OBJECT_KEYS, what)
    parts = raw.get("part")
    if not isinstance(parts, list) or not parts:
        raise SceneError(f"{what} needs at least one [[object.part]]")
    try:
        return ObjectSpec(
            name=name,
            parts=tuple(_part(p, f"{what} part {i}") for i, p in enumerate(parts)),
            mass_kg=float(raw.get("mass_kg", 0.1)),
            position_mm=_triple(raw.get("position_mm", [0, 0, 0]), f"{what}.position_mm"),
            rpy_deg=_triple(raw.get("rpy_deg", [0, 0, 0]), f"{what}.rpy_deg"),
            friction=float(raw.get("friction", 0.6)),
            spinning_friction=float(raw.get("spinning_friction", 0.001)),
            rolling_friction=float(raw.get("rolling_friction", 0.0)),
            reflectivity=float(raw.get("reflectivity", 0.5)),
            transmissive=bool(raw.get("transmissive", False)),
            material=str(raw.get("material", "")),
            fixed=bool(raw.get("fixed", False)),
            color=tuple(float(c) for c in raw.get("color", [0.6, 0.6, 0.6, 1.0])),  # type: ignore[arg-type]
            extra=dict(raw.get("extra", {})),
        )
    except (TypeError, ValueError) as err:
        raise SceneError(f"{what}: {err}") from err


_WIRE_KEYS = {
    "name",
    "length_mm",
    "diameter_mm",
    "segments",
    "start_mm",
    "yaw_deg",
    "mass_kg",
    "lifted_mm",
    "friction",
    "reflectivity",
    "material",
}


def _wire(raw: Mapping[str, Any], source: str, index: int) -> WireSpec:
    name = str(raw.get("name", f"wire{index}"))
    what = f"{source} wire {name!r}"
    _only(raw, _WIRE_KEYS, what)
    try:
        spec = WireSpec(
            name=name,
            length_mm=float(raw.get("length_mm", 300.0)),
            diameter_mm=float(raw.get("diameter_mm", 2.0)),
            segments=int(raw.get("segments", 30)),
            start_mm=_triple(raw.get("start_mm", [-150, 0, 0]), f"{what}.start_mm"),
            yaw_deg=float(raw.get("yaw_deg", 0.0)),
            mass_kg=float(raw.get("mass_kg", 0.01)),
            lifted_mm=float(raw.get("lifted_mm", 0.0)),
            friction=float(raw.get("friction", 0.8)),
            reflectivity=float(raw.get("reflectivity", 0.1)),
            material=str(raw.get("material", "wire")),
        )
    except (TypeError, ValueError) as err:
        raise SceneError(f"{what}: {err}") from err
    if spec.segments < 2 or spec.length_mm <= 0 or spec.diameter_mm <= 0:
        raise SceneError(f"{what}: needs >= 2 segments and a positive length and diameter")
    return spec


def _hand(raw: Mapping[str, Any], source: str) -> HandSpec:
    _only(raw, {"model", "position_mm", "rpy_deg", "options"}, f"{source} [hand]")
    if "model" not in raw:
        raise SceneError(f"{source} [hand] needs a model")
    return HandSpec(
        model=str(raw["model"]),
        position_mm=_triple(raw.get("position_mm", [0, 0, 300]), f"{source} hand.position_mm"),
        rpy_deg=_triple(raw.get("rpy_deg", [180, 0, 0]), f"{source} hand.rpy_deg"),
        options=dict(raw.get("options", {})),
    )


def _only(raw: Mapping[str, Any], allowed: set[str], what: str) -> None:
    if not isinstance(raw, Mapping):
        raise SceneError(f"{what} must be a table")
    unknown = sorted(set(raw) - allowed)
    if unknown:
        raise SceneError(f"{what}: unknown key(s) {', '.join(unknown)}")


def parse_scene(data: Mapping[str, Any], *, source: str = "scene") -> Scene:
    _only(
        data,
        {"name", "description", "seed", "table", "workbench", "hand", "object", "wire", "devices"},
        source,
    )
    if "table" in data and "workbench" in data:
        raise SceneError(f"{source}: give a table or a workbench, not both")
    surface = data.get("table", data.get("workbench"))
    devices = data.get("devices", {})
    if not isinstance(devices, Mapping) or not all(
        isinstance(v, Mapping) for v in devices.values()
    ):
        raise SceneError(f"{source}: [devices.NAME] entries must be tables")
    seen: set[str] = set()
    objects = tuple(_object(o, source, i) for i, o in enumerate(data.get("object", [])))
    wires = tuple(_wire(w, source, i) for i, w in enumerate(data.get("wire", [])))
    for name in [o.name for o in objects] + [w.name for w in wires]:
        if name in seen:
            raise SceneError(f"{source}: two bodies are named {name!r}")
        seen.add(name)
    scene = Scene(
        name=str(data.get("name", Path(source).stem)),
        description=str(data.get("description", "")),
        seed=int(data.get("seed", 0)),
        table=None if surface is None else _table(surface, source),
        hand=None if "hand" not in data else _hand(data["hand"], source),
        objects=objects,
        wires=wires,
        devices={str(k): dict(v) for k, v in devices.items()},
        source=source,
    )
    from graspio.emulators.world.scene_limits import check_scene  # noqa: PLC0415 (imports us)

    check_scene(scene)
    return scene
