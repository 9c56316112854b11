"""The device registry is the one vocabulary: a URL query, ``graspio emulate`` and a scene's
``[devices.NAME]`` table read the same option to the same firmware configuration, list the
same options and refuse a bad value in the same words."""

from __future__ import annotations

import argparse
import time
from typing import Any

import pytest
from graspio.emulators.device_options import CLI, SCENE, URL, DeviceKind, Option, OptionError
from graspio.emulators.registry import KINDS
from graspio.emulators.world.scene import SceneError
from graspio.tools import cli
from graspio.tools.world_devices import DEVICES, scene_config


def _sample(option: Option) -> tuple[str, Any]:
    """A value other than the default, as text and as its typed value."""
    value: Any
    if option.type is bool:
        value = not option.default
        return ("1" if value else "0"), value
    if option.choices is not None:
        value = next(c for c in reversed(option.choices) if c != option.default)
        return str(value), value
    if option.type is str:  # the bridges' sensor list
        return "0x30", ("0x30",)
    if option.type is int:
        value = int(option.low or 0) + 1 if option.high is None else int(option.high) - 1
        return str(value), (value,) if option.repeat else value
    value = (option.high or 1.0) / 2 if option.high is not None else 12.5
    return str(value), value


def _cli_config(kind: DeviceKind, argv: list[str]) -> dict[str, Any]:
    args = cli.build_parser("emulate").parse_args(["emulate", kind.name, *argv])
    args.check(args)
    config: dict[str, Any] = args.config
    return config


def _cli_argv(option: Option, text: str) -> list[str]:
    return [option.flag] if option.type is bool else [option.flag, text]


SHARED = [
    (kind, option)
    for kind in KINDS.values()
    for option in kind.options
    if len(option.scope & {URL, CLI, SCENE} & ({URL, CLI, SCENE} if kind.url else {CLI, SCENE}))
    >= 2
    and (kind.world or SCENE not in option.scope or option.scope & {URL, CLI})
]


@pytest.mark.parametrize(("kind", "option"), SHARED, ids=[f"{k.name}.{o.name}" for k, o in SHARED])
def test_an_option_reads_the_same_through_url_cli_and_scene(
    kind: DeviceKind, option: Option
) -> None:
    text, value = _sample(option)
    seen = {}
    if kind.url and URL in option.scope:
        seen[URL] = kind.from_query({option.name: [text]})
    if CLI in option.scope:
        seen[CLI] = _cli_config(kind, _cli_argv(option, text))
    if kind.world and SCENE in option.scope:
        seen[SCENE] = scene_config(kind.name, {option.name: value})
    assert len(seen) >= 2
    for where, config in seen.items():
        assert config[option.name] == value, where
    # Options the others share read the same too: one schema, one set of defaults.
    common = set.intersection(*(set(config) for config in seen.values()))
    for name in common:
        assert len({repr(config[name]) for config in seen.values()}) == 1, name


@pytest.mark.parametrize("name", [n for n, k in KINDS.items() if k.url])
def test_url_and_cli_build_the_same_firmware_configuration(name: str) -> None:
    kind = KINDS[name]
    assert kind.from_query({}) == _cli_config(kind, [])
    device = kind.standalone(kind.from_query({"timing": ["fast"]}), time.monotonic())
    assert hasattr(device, "read_output") and hasattr(device, "receive")


@pytest.mark.parametrize("name", list(KINDS))
def test_emulate_help_lists_the_registry_options(
    name: str, capsys: pytest.CaptureFixture[str]
) -> None:
    with pytest.raises(SystemExit) as stop:
        cli.main(["emulate", name, "--help"])
    assert stop.value.code == 0
    shown = capsys.readouterr().out
    for option in KINDS[name].options_in(CLI):
        assert option.flag in shown, option.name


def test_emulate_lists_every_registered_device(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        cli.main(["emulate", "--help"])
    shown = capsys.readouterr().out
    assert all(name in shown for name in KINDS)


@pytest.mark.parametrize("name", list(DEVICES))
def test_a_scene_error_lists_the_device_options(name: str) -> None:
    with pytest.raises(SceneError) as err:
        scene_config(name, {"colour": "red"})
    message = str(err.value)
    assert f"[devices.{name}]" in message and "colour" in message
    for option in KINDS[name].options_in(SCENE):
        assert option.name in message


BAD = [
    ("robotiq", "slave_id", "0", 0, "slave id 0 must be in 1..247"),
    ("robotiq", "model", "2F-99", "2F-99", "invalid choice: '2F-99'"),
    ("robotiq", "baud", "0", 0, "baud rate 0 must be in 1..12000000"),
    ("tactile-pads", "pads", "3", 3, "invalid choice: 3"),
    ("remodel-proximity", "sensors", "5", 5, "invalid choice: 5"),
    ("barrett", "firmware", "176", 176, "invalid choice: 176"),
]


@pytest.mark.parametrize("case", BAD, ids=[f"{c[0]}.{c[1]}" for c in BAD])
def test_a_bad_value_is_refused_the_same_way_everywhere(
    case: tuple[str, str, str, Any, str], capsys: pytest.CaptureFixture[str]
) -> None:
    name, key, text, value, says = case
    kind = KINDS[name]
    option = next(o for o in kind.options if o.name == key)
    if kind.url:
        with pytest.raises(OptionError, match=says.replace("(", r"\(")):
            kind.from_query({key: [text]})
    with pytest.raises(SystemExit) as stop:
        cli.main(["emulate", name, option.flag, text])
    assert stop.value.code == 2
    assert says in capsys.readouterr().err
    with pytest.raises(SceneError) as err:
        scene_config(name, {key: value})
    assert says in str(err.value)


def test_a_scene_value_of_the_wrong_type_is_refused() -> None:
    with pytest.raises(SceneError, match="'two' is not an integer"):
        scene_config("tactile-pads", {"pads": "two"})
    with pytest.raises(SceneError, match="not a bool"):
        scene_config("barrett", {"tactile": 1})


def test_the_world_and_the_url_share_the_robotiq_slave_id_default() -> None:
    from graspio.protocols.robotiq import DEFAULT_SLAVE_ID  # noqa: PLC0415

    assert scene_config("robotiq", {})["slave_id"] == (DEFAULT_SLAVE_ID,)
    assert KINDS["robotiq"].from_query({})["slave_id"] == (DEFAULT_SLAVE_ID,)


def test_cli_checks_across_options_use_the_registry_words() -> None:
    kind = KINDS["robotiq"]
    with pytest.raises(argparse.ArgumentTypeError, match="its own id"):
        args = cli.build_parser("emulate").parse_args(
            ["emulate", "robotiq", "--slave-id", "9", "--slave-id", "9"]
        )
        args.check(args)
    with pytest.raises(OptionError, match="wider than the 2F-85"):
        kind.from_query({"object_mm": ["200"]})
