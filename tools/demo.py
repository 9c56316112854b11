"""``graspio demo``: one reactive tactile re-grasp (paper 003) end to end, in real time.

The built-in world (scene ``paper003``: a 2F-85 with two 11 x 11 tactile pads over a table and
the wooden box o0) runs in this process with its devices on pseudo-terminals: the Robotiq
firmware and the tactile pad controller, both fed by pybullet, every pybullet call on the one
thread that serves the ptys, the firmware advanced before every physics step as in lock-step
(`RealtimeStepper.sync`). The real drivers open those ptys through pyserial; the simulated
wrist is adapted to the Arm interface; paper 003's controller (003_13855e38aa0055aa.txt Fig. 3)
grasps a box placed off to one side of the pads, corrects once from what the pads felt, lifts it
200 mm and holds it. The world then says whether the box is really up (or that its physics
blew up, a world fault, never a grasp outcome), and a report (Markdown, summary.json and a PNG
of the tactile maps) is written.

Exit status: 0 the grasp held, 1 it did not, 2 a usage error, 4 a world fault, 130 interrupted
(Ctrl-C or SIGTERM: every port, pty and the world are closed first).
"""

from __future__ import annotations

import argparse
import random
import time
from pathlib import Path
from typing import Any

from graspio.tools.demo_options import ReportLock, add_demo_arguments

EXIT_FAILED = 1
EXIT_WORLD_FAULT = 4


def add_parser(commands: Any) -> None:
    parser = commands.add_parser(
        "demo",
        help="one reactive tactile re-grasp (paper 003) on the built-in emulated world",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_demo_arguments(parser)
    parser.set_defaults(run=run, parser=parser)


def _say(text: str) -> None:
    print(text, flush=True)


def run(args: argparse.Namespace) -> int:
    parser: argparse.ArgumentParser = args.parser
    try:
        lock = ReportLock(args.report)
    except OSError as err:
        parser.error(str(err))
    with lock:
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    # Imported here so `graspio --help` and usage errors never load pybullet or matplotlib.
    from graspio.emulators.world.build import build_world  # noqa: PLC0415
    from graspio.emulators.world.scene import load_scene  # noqa: PLC0415

    scene = load_scene("paper003")
    obj = scene.object(args.object)
    built = build_world(scene, objects=[obj.name], start_s=time.monotonic())
    try:
        return _demo(args, built, obj.name, args.config)
    finally:
        built.close()


def _demo(args: argparse.Namespace, built: Any, name: str, config: str) -> int:
    from graspio.control.regrasp.errors import RegraspError  # noqa: PLC0415
    from graspio.control.regrasp.grasp import ReactiveGrasp  # noqa: PLC0415
    from graspio.drivers.clock import REAL_CLOCK  # noqa: PLC0415
    from graspio.drivers.errors import GraspioError  # noqa: PLC0415
    from graspio.drivers.robotiq import RobotiqGripper  # noqa: PLC0415
    from graspio.drivers.tactile_pads import TactilePads  # noqa: PLC0415
    from graspio.emulators.hosts.pty_host import PtyGroup, PtyHost  # noqa: PLC0415
    from graspio.emulators.world.build import FLOOR_Z_M  # noqa: PLC0415
    from graspio.emulators.world.faults import BlowUpWatch  # noqa: PLC0415
    from graspio.emulators.world.realtime import RealtimeStepper  # noqa: PLC0415
    from graspio.tools.demo_report import write_report  # noqa: PLC0415
    from graspio.tools.demo_verdict import verdict  # noqa: PLC0415
    from graspio.tools.regrasp_experiment import grasp_config  # noqa: PLC0415
    from graspio.tools.regrasp_trials import (  # noqa: PLC0415
        CONFIG_BY_NAME,
        HOLD_S,
        TACTILE_RATE_HZ,
        bring_up,
        judge,
        place_above,
        trial_pose,
    )
    from graspio.tools.sim_arm import SimArm  # noqa: PLC0415
    from graspio.tools.world_devices import build_device  # noqa: PLC0415

    scene = built.scene
    obj = scene.object(name)
    hand = built.hand
    assert hand is not None
    stepper = RealtimeStepper(built.world)
    watch = BlowUpWatch(built.world, {name: built.objects[name]}, floor_z_m=FLOOR_Z_M)
    devices = {
        dev: build_device(
            dev,
            built.plant(dev),
            scene.device_options(dev),
            timing=args.timing,
            start_s=time.monotonic(),
            seed=args.seed,
        )
        for dev in ("robotiq", "tactile-pads")
    }
    hosts = {dev: PtyHost(stepper.sync(device)) for dev, device in devices.items()}
    group = PtyGroup(hosts.values(), tick=stepper.tick, name="graspio-demo")
    stepper.wake = group.wake
    label = obj.extra.get("label", name)
    report = None
    error: str | None = None
    with group:
        group.start()
        pose, shift_y, shift_z, beta = trial_pose(
            obj, CONFIG_BY_NAME[config], random.Random(args.seed)
        )
        start_z = stepper.call(lambda: place_above(built, name, pose))
        _say(
            f"A Robotiq 2F-85 with two 11 x 11 tactile pads (paper 003) is emulated on "
            f"{hosts['robotiq'].path} (gripper) and {hosts['tactile-pads'].path} (pads), fed by "
            f"a pybullet world with a {label} ({name}) on the table."
        )
        _say(
            f"The grasp pose is off on purpose ({config}): shifted {shift_y:+.1f} mm sideways "
            f"and {shift_z:+.1f} mm up, turned {beta:+.0f} degrees, so the {label} covers only "
            f"part of the pads."
        )
        gripper = RobotiqGripper(hosts["robotiq"].path)
        pads = TactilePads(hosts["tactile-pads"].path, rate_hz=TACTILE_RATE_HZ)
        arm = SimArm(hand.wrist, REAL_CLOCK, run_on_world=stepper.call)
        started = time.monotonic()
        try:
            bring_up(gripper, pads, arm)
            _say(
                "Gripper activated, pads streaming at 50 Hz; the arm brings the open jaws "
                "around the object..."
            )
            arm.move_to(pose)
            report = ReactiveGrasp(gripper, pads, arm, REAL_CLOCK, grasp_config()).run()
            REAL_CLOCK.sleep(HOLD_S)
        except (GraspioError, RegraspError) as err:
            error = f"{type(err).__name__}: {err}"
        finally:
            pads.close()
            gripper.close()
            arm.close()
        held_up, lift_mm, held = stepper.call(lambda: judge(built, name, start_z))
        fault = stepper.call(watch.check)
        lag = stepper.lag
    told = verdict(report, success=held_up, lift_mm=lift_mm, held=held, fault=fault, error=error)
    for line in told.lines:
        _say(line)
    if lag.max_behind_s > 0.05 or lag.skipped_steps:
        _say(
            f"The world fell behind real time by up to {lag.max_behind_s * 1000:.0f} ms "
            f"({lag.skipped_steps} steps skipped)."
        )
    write_report(
        args.report,
        report,
        told,
        name=name,
        config=config,
        shifts=(shift_y, shift_z, beta),
        lift_mm=lift_mm,
        held=held,
        fault=fault,
        lag=lag.as_dict(),
        wall_s=time.monotonic() - started,
    )
    _say(f"Report: {Path(args.report) / 'README.md'}")
    if fault is not None:
        return EXIT_WORLD_FAULT
    return 0 if told.success else EXIT_FAILED
