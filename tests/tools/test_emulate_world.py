"""`graspio emulate DEVICE [DEVICE ...] --world SCENE`: several devices fed by one world, each on
its own pty, read by the real drivers; and the world stepped in real time beside its devices while
a simulated arm on another thread moves the wrist (every pybullet call on the loop thread)."""

from __future__ import annotations

import math
import os
import selectors
import signal
import stat
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from types import TracebackType
from typing import TypeVar

import pytest
from graspio.drivers.clock import REAL_CLOCK
from graspio.drivers.interfaces import Frame, MoveOutcome
from graspio.drivers.robotiq import RobotiqGripper
from graspio.drivers.tactile_pads import TactilePads
from graspio.emulators.hosts.pty_host import PtyGroup, PtyHost
from graspio.emulators.world.build import build_world
from graspio.emulators.world.realtime import RealtimeStepper
from graspio.emulators.world.scene import load_scene
from graspio.tools.emulate_world import world_argv
from graspio.tools.sim_arm import SimArm
from graspio.tools.world_devices import build_device

GRASPIO = [sys.executable, "-m", "graspio.tools"]
START_TIMEOUT_S = 20.0
T = TypeVar("T")


class WorldDaemon:
    """``graspio emulate ... --world ...`` as a child process; ``lines`` are the first
    ``expect`` lines it printed (read from the raw fd, so none waits in a Python buffer)."""

    def __init__(self, *args: str, expect: int) -> None:
        self.process = subprocess.Popen(
            [*GRASPIO, "emulate", *args],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        self.lines: list[str] = []
        self.rest = b""
        self.stderr = ""
        self._stopped = False
        try:
            self.lines = self._read_lines(expect)
        except BaseException:
            self.stop()
            raise

    def _read_lines(self, count: int) -> list[str]:
        assert self.process.stdout is not None
        fd = self.process.stdout.fileno()
        data = b""
        deadline = time.monotonic() + START_TIMEOUT_S
        with selectors.DefaultSelector() as selector:
            selector.register(fd, selectors.EVENT_READ)
            while data.count(b"\n") < count:
                left = deadline - time.monotonic()
                if left <= 0 or not selector.select(left):
                    raise AssertionError(f"the daemon printed only {data!r}")
                chunk = os.read(fd, 4096)
                if not chunk:
                    raise AssertionError(f"the daemon ended after printing {data!r}")
                data += chunk
        *lines, self.rest = data.split(b"\n", count)
        return [line.decode() for line in lines]

    def stop(self, sig: int = signal.SIGTERM) -> int:
        """Signal, wait (bounded, SIGKILL last), collect what is left; the exit code.
        Idempotent."""
        process = self.process
        if self._stopped:
            return process.returncode
        self._stopped = True
        if process.poll() is None:
            process.send_signal(sig)
            try:
                process.wait(10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        if process.stdout is not None:
            self.rest += process.stdout.read()
            process.stdout.close()
        if process.stderr is not None:
            self.stderr = process.stderr.read().decode()
            process.stderr.close()
        return process.returncode

    def __enter__(self) -> WorldDaemon:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()


def _is_pty(path: str) -> bool:
    return stat.S_ISCHR(os.stat(path).st_mode)


def test_world_argv_routes_only_emulate_with_world() -> None:
    assert world_argv(["emulate", "robotiq", "--world", "paper003"]) == [
        "robotiq",
        "--world",
        "paper003",
    ]
    assert world_argv(["emulate", "a", "b", "--world=x.toml"]) == ["a", "b", "--world=x.toml"]
    assert world_argv(["emulate", "robotiq", "--timing", "fast"]) is None
    assert world_argv(["bench", "robotiq", "--world", "paper003"]) is None
    assert world_argv([]) is None


@pytest.mark.slow
def test_two_devices_on_one_world_answer_their_drivers() -> None:
    daemon = WorldDaemon(
        "robotiq", "tactile-pads", "--world", "paper003", "--timing", "fast", expect=2
    )
    with daemon:
        gripper_port, pads_port = daemon.lines
        assert gripper_port.startswith("/dev/pts/") and _is_pty(gripper_port)
        assert pads_port.startswith("/dev/pts/") and _is_pty(pads_port)
        assert gripper_port != pads_port
        with RobotiqGripper(gripper_port) as gripper:
            assert gripper.activate().activated
            result = gripper.close_jaws()
            assert result is not None
            assert result.outcome is not MoveOutcome.FAULT
            assert result.state.position_mm < gripper.stroke_mm  # the jaws moved
        with TactilePads(pads_port) as pads:
            pads.configure()
            pads.activate(50)
            sample = pads.read(1.0)
            assert sample.pad_id in (0, 1)
    assert daemon.stop() == 0
    assert daemon.rest == b""  # nothing but the paths on standard output
    assert "robotiq on /dev/pts/" in daemon.stderr
    assert "tactile-pads on /dev/pts/" in daemon.stderr


@pytest.mark.slow
def test_link_folder_holds_a_link_per_device(tmp_path: Path) -> None:
    args = ("robotiq", "tactile-pads", "--world", "paper003", "--timing", "fast")
    robotiq, pads = tmp_path / "robotiq", tmp_path / "tactile-pads"
    with WorldDaemon(*args, "--link", str(tmp_path), expect=2) as daemon:
        assert daemon.lines == [str(robotiq), str(pads)]
        for link in (robotiq, pads):
            assert link.is_symlink() and os.readlink(link).startswith("/dev/pts/")
        with RobotiqGripper(str(robotiq)) as gripper:
            gripper.update()
        assert daemon.stop(signal.SIGINT) == 0
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
@pytest.mark.parametrize("link", [False, True])
def test_one_device_keeps_the_single_device_contract(tmp_path: Path, link: bool) -> None:
    extra = ("--link", str(tmp_path / "gripper")) if link else ()
    args = ("robotiq", "--world", "paper003", "--timing", "fast", *extra)
    with WorldDaemon(*args, expect=1) as daemon:
        (first,) = daemon.lines
        if link:
            assert first == str(tmp_path / "gripper")
            assert os.readlink(first).startswith("/dev/pts/")
        else:
            assert first.startswith("/dev/pts/")
        assert _is_pty(first)
        with RobotiqGripper(first) as gripper:
            gripper.update()
        assert daemon.stop() == 0
    assert daemon.rest == b""
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["barrett", "--world", "paper003"], ["does not feed barrett", "robotiq, tactile-pads"]),
        (["robotiq", "--world", "no-such-scene"], ["unknown scene 'no-such-scene'", "paper003"]),
        (["robotiq", "tactile-pads", "--world", "paper003", "--link", "FILE"], ["existing folder"]),
    ],
    ids=["device-not-fed", "unknown-scene", "link-not-a-folder"],
)
def test_refusals_exit_2_and_say_why(tmp_path: Path, args: list[str], says: list[str]) -> None:
    (tmp_path / "FILE").write_text("")
    done = subprocess.run(
        [*GRASPIO, "emulate", *args],
        cwd=tmp_path,
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert done.returncode == 2, done.stderr
    assert done.stdout == ""
    for text in says:
        assert text in done.stderr


class _Recorded:
    """``stepper.call``, recording the thread each world call ran on."""

    def __init__(self, stepper: RealtimeStepper) -> None:
        self.stepper = stepper
        self.threads: set[int] = set()

    def __call__(self, fn: Callable[[], T]) -> T:
        def run() -> T:
            self.threads.add(threading.get_ident())
            return fn()

        return self.stepper.call(run)


def _distance(a: tuple[float, float, float], b: tuple[float, float, float]) -> float:
    return math.dist(a, b)


@pytest.mark.slow
def test_the_arm_moves_the_wrist_of_a_realtime_world_from_another_thread() -> None:
    with build_world(load_scene("paper003"), start_s=time.monotonic()) as built:
        assert built.hand is not None
        stepping: set[int] = set()
        built.world.add_step_hook(lambda _t, _dt: stepping.add(threading.get_ident()))
        now = time.monotonic()
        scene = built.scene
        device = build_device(
            "robotiq",
            built.plant("robotiq"),
            scene.device_options("robotiq"),
            timing="fast",
            start_s=now,
            seed=0,
        )
        stepper = RealtimeStepper(built.world)
        host = PtyHost(stepper.sync(device))  # held to the world's time, as the daemon does
        with PtyGroup([host], name="test-world", tick=stepper.tick) as group:
            stepper.wake = group.wake
            group.start()
            on_world = _Recorded(stepper)
            arm = SimArm(built.hand.wrist, REAL_CLOCK, run_on_world=on_world)
            arm.open()
            arm.activate()
            before = arm.update().pose.position_m
            after = arm.move_relative((0.0, 0.0, -0.02), frame=Frame.TOOL)
            assert after is not None and not after.moving
            moved = _distance(before, arm.update().pose.position_m)
            assert moved == pytest.approx(0.020, abs=0.001)
            # The gripper on the same loop still answers while the world runs.
            with RobotiqGripper(group.hosts[0].path) as gripper:
                assert gripper.activate().activated
            arm.close()
        main = threading.get_ident()
        assert len(on_world.threads) == 1 and main not in on_world.threads
        assert stepping == on_world.threads  # arm calls ran on the thread that steps the world


def _large_scene(path: Path) -> None:
    """A legal scene slow to build (100 balls, two 1.5 m wires of 200 segments, at the limits)
    with the 2F-85 feeding a Robotiq."""
    lines = ['name = "large"', "[hand]", 'model = "2f-85"', "position_mm = [-150, -240, 160]"]
    lines += ["rpy_deg = [180, 0, 0]", "[devices.robotiq]", 'model = "2F-85"']
    for i in range(100):
        x, y = (i % 10) * 50 - 225, (i // 10) * 50 - 225  # a grid: none starts inside another
        lines += [
            "[[object]]",
            f'name = "ball{i}"',
            "mass_kg = 0.05",
            f"position_mm = [{x}, {y}, 30]",
        ]
        lines += ["[[object.part]]", 'shape = "sphere"', "size_mm = [40]"]
    for i in range(2):
        lines += ["[[wire]]", f'name = "wire{i}"', "length_mm = 1500", "segments = 200"]
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.slow
def test_sigterm_during_a_world_build_ends_it_at_once_and_cleanly(tmp_path: Path) -> None:
    scene = tmp_path / "large.toml"
    _large_scene(scene)
    # -v: the daemon says (debug) when its build begins, with its signal handlers in place.
    process = subprocess.Popen(
        [*GRASPIO, "-v", "emulate", "robotiq", "--world", str(scene)],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert process.stderr is not None
        said = [process.stderr.readline()]  # the scene is read within seconds
        while said[-1] and "building world large" not in said[-1]:
            said.append(process.stderr.readline())  # other debug lines first, if any
        assert said[-1], f"the daemon ended before its build: {said}"
        time.sleep(0.1)  # into the build, which takes about a second more
        assert process.poll() is None
        process.send_signal(signal.SIGTERM)
        out, err = process.communicate(timeout=2.0)  # the bound
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    assert process.returncode == 0, err
    assert out == ""  # no port was ever served
    assert "Traceback" not in err
    assert err.strip().splitlines() == ["graspio INFO graspio.emulate: signal 15: shutting down"]
