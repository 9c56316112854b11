"""The registry's entries for the sensor boards, the REMODEL fingers and the I2C bridges
(`graspio.emulators.registry` holds the one `KINDS` table; see its docstring)."""

from __future__ import annotations

from typing import Any

from graspio.emulators.device import ByteDevice
from graspio.emulators.device_options import (
    SEED,
    STANDALONE,
    TIMING,
    WORLD,
    Config,
    DeviceKind,
    Option,
)
from graspio.protocols.framed_messages import PROXIMITY_DEFAULT_RATE_HZ, TACTILE_DEFAULT_RATE_HZ
from graspio.protocols.remodel import MAX_PROXIMITY_SENSORS

GREY = 0.18
"""Reflectivity of the analytic plants' targets (a grey card)."""


def _distance(name: str, help: str, metavar: str = "D") -> Option:
    return Option(
        name,
        float,
        help,
        unit="mm",
        low=0.0,
        scope=STANDALONE,
        what="distance (mm)",
        metavar=metavar,
    )


def _pressure(help: str) -> Option:
    return Option(
        "press_kpa",
        float,
        help,
        unit="kPa",
        low=0.0,
        scope=STANDALONE,
        what="pressure (kPa)",
        metavar="P",
    )


REFLECTIVITY = Option(
    "reflectivity",
    float,
    "the target's IR reflectivity (0..1)",
    default=GREY,
    low=0.0,
    high=1.0,
    scope=STANDALONE,
    metavar="Q",
)
FINGER = Option(
    "finger",
    str,
    "the Hand-E finger carrying it",
    default="left",
    choices=("left", "right"),
    scope=WORLD,
)


# -- framed sensor boards ---------------------------------------------------------------------


def _proximity(config: Config, plant: Any, timing: str, start_s: float, seed: int) -> ByteDevice:
    from graspio.emulators.firmware.proximity_board import proximity_board  # noqa: PLC0415

    return proximity_board(plant=plant, timing=timing, start_s=start_s, noise_seed=seed)


def _proximity_plant(config: Config) -> Any:
    from graspio.emulators.sensor_plants import NoSurfacePlant, PlanePlant  # noqa: PLC0415

    distance = config["surface_mm"]
    return NoSurfacePlant() if distance is None else PlanePlant(distance, GREY)


def _proximity_protocol() -> type:
    from graspio.emulators.sensor_plants import ProximityPlant  # noqa: PLC0415

    return ProximityPlant


PROXIMITY = DeviceKind(
    "proximity",
    "fingertip proximity board (PIC18F4550, paper 000), framed stream",
    (
        _distance("surface_mm", "a grey plane D mm before every fingertip"),
        SEED,
        TIMING,
        Option(
            "max_range_mm", float, "the rays' reach", unit="mm", default=100.0, low=0.0, scope=WORLD
        ),
        Option(
            "ambient_counts",
            float,
            "ambient light on every receiver",
            unit="counts",
            default=0.0,
            low=0.0,
            scope=WORLD,
        ),
    ),
    _proximity,
    _proximity_plant,
    _proximity_protocol,
    float(PROXIMITY_DEFAULT_RATE_HZ),
    sample=lambda plant: lambda t: (plant.rays(t), plant.ambient(t)),
)


def _pads(config: Config, plant: Any, timing: str, start_s: float, seed: int) -> ByteDevice:
    from graspio.emulators.firmware.tactile_pads import tactile_pads  # noqa: PLC0415

    return tactile_pads(
        pads=config["pads"], plant=plant, timing=timing, start_s=start_s, noise_seed=seed
    )


def _pads_plant(config: Config) -> Any:
    from graspio.emulators.sensor_plants import NoContactPlant, PatchContactPlant  # noqa: PLC0415

    pressure = config["press_kpa"]
    return NoContactPlant() if pressure is None else PatchContactPlant(pressure, 4.0)


def _contact_protocol() -> type:
    from graspio.emulators.sensor_plants import ContactPlant  # noqa: PLC0415

    return ContactPlant


TACTILE_PADS = DeviceKind(
    "tactile-pads",
    "11 x 11 tactile pad controller (paper 003), framed stream",
    (
        Option("pads", int, "pads fitted", default=2, choices=(1, 2)),
        _pressure("a 4 mm patch pressing P kPa on each pad"),
        SEED,
        TIMING,
    ),
    _pads,
    _pads_plant,
    _contact_protocol,
    float(TACTILE_DEFAULT_RATE_HZ),
    sample=lambda plant: lambda t: (plant.pad_pressure_kpa(0, t), plant.pad_pressure_kpa(1, t)),
)


# -- REMODEL fingers (paper 002) --------------------------------------------------------------


def _remodel_tactile(
    config: Config, plant: Any, timing: str, start_s: float, seed: int
) -> ByteDevice:
    from graspio.emulators.firmware.remodel_tactile import remodel_tactile  # noqa: PLC0415

    return remodel_tactile(plant=plant, timing=timing, start_s=start_s, seed=seed)


def _taxel_plant(config: Config) -> Any:
    from graspio.emulators.remodel_plants import (  # noqa: PLC0415
        NoContactTaxelPlant,
        UniformPressurePlant,
    )

    pressure = config["press_kpa"]
    return NoContactTaxelPlant() if pressure is None else UniformPressurePlant(pressure)


def _taxel_protocol() -> type:
    from graspio.emulators.remodel_plants import TaxelPlant  # noqa: PLC0415

    return TaxelPlant


REMODEL_TACTILE = DeviceKind(
    "remodel-tactile",
    "REMODEL 5 x 5 tactile finger (paper 002)",
    (
        _pressure("P kPa on every taxel (default: no contact)"),
        SEED,
        TIMING,
        FINGER,
        Option(
            "stiffness_kpa_per_mm",
            float,
            "the pad's stiffness (default: the world's)",
            unit="kPa/mm",
            low=0.0,
            scope=WORLD,
        ),
    ),
    _remodel_tactile,
    _taxel_plant,
    _taxel_protocol,
    50.0,  # the host's poll
    sample=lambda plant: plant.taxel_pressure_kpa,
)


def _range_plant(config: Config) -> Any:
    from graspio.emulators.range_plant import FixedTargetPlant, NoTargetPlant  # noqa: PLC0415

    distance = config["target_mm"]
    return (
        NoTargetPlant() if distance is None else FixedTargetPlant(distance, config["reflectivity"])
    )


def _range_protocol() -> type:
    from graspio.emulators.range_plant import RangePlant  # noqa: PLC0415

    return RangePlant


def _remodel_proximity(
    config: Config, plant: Any, timing: str, start_s: float, seed: int
) -> ByteDevice:
    from graspio.emulators.firmware.remodel_proximity import remodel_proximity  # noqa: PLC0415

    return remodel_proximity(
        sensors=config["sensors"], plant=plant, timing=timing, start_s=start_s, seed=seed
    )


TARGET = _distance("target_mm", "a grey target D mm before every sensor")

REMODEL_PROXIMITY = DeviceKind(
    "remodel-proximity",
    "REMODEL proximity finger: VL6180X sensors behind its PIC",
    (
        Option(
            "sensors",
            int,
            "VL6180X sensors fitted",
            default=MAX_PROXIMITY_SENSORS,
            choices=tuple(range(1, MAX_PROXIMITY_SENSORS + 1)),
        ),
        TARGET,
        REFLECTIVITY,
        SEED,
        TIMING,
        FINGER,
    ),
    _remodel_proximity,
    _range_plant,
    _range_protocol,
    50.0,  # the host's poll
    sample=lambda plant: lambda t: [plant.target(sensor, t) for sensor in range(4)],
)


# -- I2C bridges with VL6180X behind them -----------------------------------------------------


def _sensor_specs(config: Config) -> list[Any]:
    from graspio.emulators.firmware import i2c_bridges  # noqa: PLC0415

    return [i2c_bridges.parse_sensor_option(text) for text in config["vl6180x"]]


def bridge_kind(name: str, summary: str) -> DeviceKind:
    def check(config: Config) -> None:
        from graspio.emulators.firmware import i2c_bridges  # noqa: PLC0415

        i2c_bridges.check_sensors(name, _sensor_specs(config))

    def build(config: Config, plant: Any, timing: str, start_s: float, seed: int) -> ByteDevice:
        from graspio.emulators.firmware import i2c_bridges  # noqa: PLC0415

        return i2c_bridges.bridge_with_sensors(
            name,  # type: ignore[arg-type]  # a BridgeKind: the two entries below
            _sensor_specs(config),
            plant=plant,
            timing=timing,
            start_s=start_s,
            seed=seed,
        )

    return DeviceKind(
        name,
        summary,
        (
            Option(
                "vl6180x",
                str,
                "a VL6180X answering at ADDR after bring-up, its chip enable on PIN "
                "(repeatable; default one at 0x29)",
                default=("0x29",),
                repeat=True,
                scope=STANDALONE,
                metavar="ADDR[,ce=PIN]",
            ),
            TARGET,
            REFLECTIVITY,
            SEED,
            TIMING,
        ),
        build,
        _range_plant,
        _range_protocol,
        50.0,
        check=check,
        world=False,
    )
