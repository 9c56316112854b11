"""``graspio demo``: one reactive tactile re-grasp (paper 003) end to end, in real time.

The built-in world (scene ``paper003``: a 2F-85 with two 11 x 11 tactile pads over a table and
the wooden box o0) runs in this process with its devices on pseudo-terminals: the Robotiq
firmware and the tactile pad controller, both fed by pybullet, every pybullet call on the one
thread that serves the ptys. The real drivers open those ptys through pyserial; the simulated
wrist is adapted to the Arm interface; paper 003's controller (003_13855e38aa0055aa.txt Fig. 3)
grasps a box placed off to one side of the pads, corrects once from what the pads felt, lifts it
200 mm and holds it. The world then says whether the box is really up, and a report (Markdown and
a PNG of the tactile maps) is written.
"""

from __future__ import annotations

import argparse
import json
import random
import time
from pathlib import Path
from typing import Any

import numpy as np
from graspio.control.regrasp.grasp import ReactiveGrasp
from graspio.control.regrasp.report import GraspReport
from graspio.drivers.clock import REAL_CLOCK
from graspio.drivers.robotiq import RobotiqGripper
from graspio.drivers.tactile_pads import TactilePads
from graspio.emulators.hosts.pty_host import PtyGroup, PtyHost
from graspio.emulators.world.build import BuiltWorld, build_world
from graspio.emulators.world.realtime import RealtimeStepper
from graspio.emulators.world.scene import load_scene
from graspio.tools.regrasp_experiment import TrialRecord, grasp_config, record_maps
from graspio.tools.regrasp_report import tactile_figure
from graspio.tools.regrasp_trials import (
    CONFIG_BY_NAME,
    HOLD_S,
    TACTILE_RATE_HZ,
    bring_up,
    judge,
    place_above,
    trial_pose,
)
from graspio.tools.sim_arm import SimArm
from graspio.tools.world_devices import build_device

DEFAULT_REPORT = Path("graspio-reports") / "demo"


def add_parser(commands: Any) -> None:
    parser = commands.add_parser(
        "demo",
        help="one reactive tactile re-grasp (paper 003) on the built-in emulated world",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--object", default="o0", help="paper 003 object o0..o9 (default o0)")
    parser.add_argument(
        "--config",
        default="y 10 %",
        choices=sorted(CONFIG_BY_NAME),
        help="the initial pose error (default 'y 10 %%': a direct grasp of the box fails there)",
    )
    parser.add_argument("--seed", type=int, default=0, help="which side the error goes to")
    parser.add_argument(
        "--timing",
        choices=("reference", "fast"),
        default="reference",
        help="emulator timing profile (default reference)",
    )
    parser.add_argument(
        "--report",
        type=Path,
        default=DEFAULT_REPORT,
        metavar="DIR",
        help=f"report folder (default {DEFAULT_REPORT})",
    )
    parser.set_defaults(run=run)


def _say(text: str) -> None:
    print(text, flush=True)


def run(args: argparse.Namespace) -> int:
    scene = load_scene("paper003")
    obj = scene.object(args.object)
    config = CONFIG_BY_NAME[args.config]
    built = build_world(scene, objects=[obj.name], start_s=time.monotonic())
    try:
        return _demo(args, built, obj.name, config.name)
    finally:
        built.close()


def _demo(args: argparse.Namespace, built: BuiltWorld, name: str, config: str) -> int:
    scene = built.scene
    obj = scene.object(name)
    hand = built.hand
    assert hand is not None
    stepper = RealtimeStepper(built.world)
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
    hosts = {dev: PtyHost(device) for dev, device in devices.items()}
    group = PtyGroup(hosts.values(), tick=stepper.tick, name="graspio-demo")
    stepper.wake = group.wake
    label = obj.extra.get("label", name)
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
            success, lift_mm, held = stepper.call(lambda: judge(built, name, start_z))
        finally:
            pads.close()
            gripper.close()
            arm.close()
    _tell(report, lift_mm, held, success)
    _write_report(
        args.report,
        report,
        name=name,
        config=config,
        shifts=(shift_y, shift_z, beta),
        lift_mm=lift_mm,
        held=held,
        success=success,
        wall_s=time.monotonic() - started,
    )
    _say(f"Report: {args.report / 'README.md'}")
    return 0 if success else 1


def _tell(report: GraspReport, lift_mm: float, held: bool, success: bool) -> None:
    if report.contact_force_n is not None:
        _say(
            f"First contact on both pads at {report.contact_force_n:.0f} N, jaws "
            f"{report.contact_opening_mm or 0:.1f} mm apart (forces commanded, in order: "
            f"{', '.join(f'{f:.0f}' for f in report.forces_n)} N)."
        )
    c = report.correction
    if c is not None and report.move is not None:
        _say(
            f"The pads said the grasp was off: correction dy {c.dy_mm:+.1f} mm, dz "
            f"{c.dz_mm:+.1f} mm, beta {np.degrees(c.beta_rad):+.1f} degrees. The jaws opened, "
            "the arm made that one move, and the jaws closed again at full force."
        )
    elif c is not None:
        _say("The pads said the grasp was already centred: no correction move.")
    _say(
        f"Lifted and held: the object is {lift_mm:.0f} mm above where it stood and "
        f"{'still between' if held else 'no longer between'} the pads."
    )
    _say(
        "Success: the re-grasp held."
        if success
        else f"The grasp did not hold (controller outcome: {report.outcome.name})."
    )


def _write_report(
    out: Path,
    report: GraspReport,
    *,
    name: str,
    config: str,
    shifts: tuple[float, float, float],
    lift_mm: float,
    held: bool,
    success: bool,
    wall_s: float,
) -> None:
    out.mkdir(parents=True, exist_ok=True)
    c = report.correction
    rec = TrialRecord(
        obj=name,
        config=config,
        index=0,
        reactive=True,
        success=success,
        lift_mm=round(lift_mm, 2),
        between_pads=held,
        outcome=report.outcome.name,
        shift_y_mm=shifts[0],
        shift_z_mm=shifts[1],
        beta_deg=shifts[2],
        correction=None if c is None else (c.dy_mm, c.dz_mm, float(np.degrees(c.beta_rad))),
        contact_maps=record_maps(report.contact_maps),
        final_maps=record_maps(report.final_maps),
        sim_s=wall_s,
    )
    figure = tactile_figure([rec], out / "tactile-maps.png") if rec.correction else False
    summary = {
        "demo": "reactive-regrasp",
        "object": name,
        "config": config,
        "success": success,
        "lift_mm": round(lift_mm, 1),
        "between_pads": held,
        "outcome": report.outcome.name,
        "correction": rec.correction,
        "wall_s": round(wall_s, 1),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    lines = [
        "# graspio demo: one reactive tactile re-grasp (paper 003)",
        "",
        f"Object {name}, initial pose error {config} (y {shifts[0]:+.1f} mm, z "
        f"{shifts[1]:+.1f} mm, beta {shifts[2]:+.0f} deg); real time through pty devices and "
        "the real drivers.",
        "",
        f"- outcome: **{'success' if success else 'failure'}** ({report.outcome.name}); "
        f"lifted {lift_mm:.0f} mm, {'between' if held else 'not between'} the pads after the hold",
        f"- correction: {rec.correction}",
        "",
    ]
    if figure:
        lines += ["![tactile maps before and after the correction](tactile-maps.png)", ""]
    (out / "README.md").write_text("\n".join(lines), encoding="utf-8")
