"""Every option of every command except the demo is checked before any work starts: a bad value
is argparse's one-line usage error and exit 2, never a traceback (issue 10, "Refuse before
working")."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from graspio.tools import cli, regrasp_names
from graspio.tools.options import choice_of

REFUSED = [
    # emulate robotiq
    (["emulate", "robotiq", "--object-mm", "-5"], "--object-mm: distance (mm) -5 must be >= 0"),
    (["emulate", "robotiq", "--object-mm", "nan"], "is not a finite number"),
    (["emulate", "robotiq", "--object-mm", "90"], "wider than the 2F-85 opens (85 mm)"),
    (["emulate", "robotiq", "--model", "Hand-E", "--object-mm", "51"], "Hand-E opens (50 mm)"),
    (["emulate", "robotiq", "--model", "2F-99"], "invalid choice: '2F-99'"),
    (["emulate", "robotiq", "--baud", "0"], "--baud: baud rate 0 must be in 1..12000000"),
    (["emulate", "robotiq", "--baud", "9600.5"], "'9600.5' is not an integer"),
    (["emulate", "robotiq", "--slave-id", "0"], "slave id 0 must be in 1..247"),
    (["emulate", "robotiq", "--slave-id", "248"], "slave id 248 must be in 1..247"),
    (["emulate", "robotiq", "--slave-id", "9", "--slave-id", "9"], "its own id (given 9, 9)"),
    (["emulate", "robotiq", "--timing", "slow"], "invalid choice: 'slow'"),
    # emulate barrett
    (["emulate", "barrett", "--firmware", "176"], "invalid choice: 176"),
    # emulate sensors
    (["emulate", "proximity", "--surface-mm", "-1"], "distance (mm) -1 must be >= 0"),
    (["emulate", "proximity", "--seed", "1.5"], "--seed: '1.5' is not an integer"),
    (["emulate", "tactile-pads", "--press-kpa", "-3"], "pressure (kPa) -3 must be >= 0"),
    (["emulate", "tactile-pads", "--pads", "3"], "invalid choice: 3"),
    (["emulate", "remodel-tactile", "--press-kpa", "-0.1"], "pressure (kPa) -0.1 must be >= 0"),
    (["emulate", "remodel-proximity", "--sensors", "5"], "invalid choice: 5"),
    (["emulate", "remodel-proximity", "--target-mm", "-2"], "distance (mm) -2 must be >= 0"),
    (["emulate", "buspirate", "--vl6180x", "0x99"], "VL6180X address 0x99 is not 7-bit"),
    (["emulate", "usb-iss", "--vl6180x", "0x30,ce=Z9"], "has no pin 'Z9'"),
    (["emulate", "usb-iss", "--vl6180x", "zz"], "'zz' is not an address"),
    (["emulate", "buspirate", "--target-mm", "-5"], "distance (mm) -5 must be >= 0"),
    # emulate --world
    (["emulate", "robotiq", "--world", "paper003", "--seed", "x"], "'x' is not an integer"),
    (["emulate", "robotiq", "--world", "no-such-scene"], "no-such-scene"),
    # experiment
    (["experiment", "reactive-regrasp", "--trials", "0"], "trials 0 must be at least 1"),
    (["experiment", "reactive-regrasp", "--workers", "0"], "workers 0 must be at least 1"),
    (["experiment", "reactive-regrasp", "--seed", "x"], "--seed: 'x' is not an integer"),
    (["experiment", "reactive-regrasp", "--objects", "o42"], "unknown object 'o42'; known: 'o0'"),
    (["experiment", "reactive-regrasp", "--configs", "q 5"], "known: 'z 10 %'"),
    (["experiment", "nope"], "invalid choice: 'nope'"),
    # bench
    (["bench", "world", "--steps", "0"], "steps 0 must be at least 1"),
    (["bench", "world", "--repeats", "-1"], "repeats -1 must be at least 1"),
    (["bench", "world", "--grasp-s", "0"], "duration (s) 0 must be > 0"),
    (["bench", "robotiq", "--rounds", "0"], "rounds 0 must be at least 1"),
    (["bench", "robotiq", "--seconds", "-1"], "duration (s) -1 must be > 0"),
    (["bench", "barrett", "--seconds", "inf"], "is not a finite number"),
    (["bench", "sensors", "--stream-seconds", "0"], "duration (s) 0 must be > 0"),
    (["bench", "nope"], "invalid choice: 'nope'"),
    # global
    (["--log-level", "LOUD", "bench"], "'LOUD' is not one of DEBUG, INFO, WARNING, ERROR"),
    (["-v", "-q", "bench"], "not allowed with argument"),
    (["nope"], "invalid choice: 'nope'"),
    ([], "the following arguments are required: COMMAND"),
]


@pytest.mark.parametrize(("argv", "message"), REFUSED, ids=[" ".join(a) for a, _ in REFUSED])
def test_a_bad_option_is_a_one_line_usage_error(
    argv: list[str],
    message: str,
    capsys: pytest.CaptureFixture[str],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(tmp_path)  # a refused experiment must leave no default report behind
    with pytest.raises(SystemExit) as stop:
        cli.main(argv)
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("graspio")
    assert err.count("error:") == 1
    assert list(tmp_path.iterdir()) == []


def test_a_report_folder_with_a_file_in_the_way_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "report"
    blocker.write_text("not a folder")
    with pytest.raises(SystemExit) as stop:
        cli.main(["experiment", "reactive-regrasp", "--trials", "1", "--report", str(blocker)])
    assert stop.value.code == 2
    assert f"{blocker} is in the way" in capsys.readouterr().err
    with pytest.raises(SystemExit):  # a folder under a file cannot be made either
        cli.main(["experiment", "reactive-regrasp", "--report", str(blocker / "sub")])
    assert "cannot write a report" in capsys.readouterr().err


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes in read-only folders")
def test_a_read_only_report_folder_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        with pytest.raises(SystemExit) as stop:
            cli.main(["experiment", "reactive-regrasp", "--report", str(folder / "out")])
        assert stop.value.code == 2
        assert "cannot write a report" in capsys.readouterr().err
        with pytest.raises(SystemExit):
            cli.main(["experiment", "reactive-regrasp", "--report", str(folder)])
        assert "Permission denied" in capsys.readouterr().err
    finally:
        folder.chmod(0o700)
    assert list(folder.iterdir()) == []  # the probe file went away


def test_an_experiment_with_no_trials_left_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    # A cell Table II marks n/a: asking for it alone would run nothing.
    from graspio.tools.regrasp_trials import TABLE_II_COUNTS  # noqa: PLC0415

    empty = [(o, c) for (o, c), n in TABLE_II_COUNTS.items() if n == 0]
    assert empty, "Table II has n/a cells"
    obj, config = empty[0]
    with pytest.raises(SystemExit) as stop:
        cli.main(["experiment", "reactive-regrasp", "--objects", obj, "--configs", config])
    assert stop.value.code == 2
    assert "no trials" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("spelling", "name"),
    [
        ("beta 10", "β 10°"),
        ("BETA 20 deg", "β 20°"),
        ("beta30", "β 30°"),
        ("β 10°", "β 10°"),
        ("y beta 10", "y β 10"),
        ("y b 20", "y β 20"),
        ("Y 10%", "y 10 %"),
        ("yz 30 percent", "yz 30 %"),
        ("z 10 %", "z 10 %"),
    ],
)
def test_ascii_spellings_name_the_configurations(spelling: str, name: str) -> None:
    assert choice_of(regrasp_names.CONFIG_NAMES, "configuration")(spelling) == name


def test_the_parser_names_are_the_trials_names() -> None:
    from graspio.tools import regrasp_trials  # noqa: PLC0415 (imports the world)

    assert regrasp_names.OBJECTS == regrasp_trials.OBJECTS
    assert tuple(c.name for c in regrasp_trials.CONFIGS) == regrasp_names.CONFIG_NAMES


def test_ascii_spellings_reach_the_trials(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    seen: dict[str, object] = {}

    def run(args: object) -> int:
        seen["specs"] = args.specs  # type: ignore[attr-defined]
        return 0

    from graspio.tools import experiment  # noqa: PLC0415

    monkeypatch.setattr(experiment, "run_reactive_regrasp", run)
    argv = ["-q", "experiment", "reactive-regrasp", "--trials", "1", "--report", str(tmp_path)]
    assert cli.main([*argv, "--objects", "o0", "--configs", "beta 10", "y beta 10"]) == 0
    specs = seen["specs"]
    assert {s.config for s in specs} == {"β 10°", "y β 10"}  # type: ignore[attr-defined]
