"""``graspio bench barrett``: full-hand `update()` rates and the puck codec's frame rate.

Measured side by side in one run, in interleaved rounds: positions alone in process (the
``graspio`` python-can interface, wall clock) and over python-can's slcan adapter on a pty
against a ``graspio emulate barrett`` daemon in its own process, then all sensors over slcan
(positions and inner-link encoders, strain gauges, four tactile pads, F/T). The emulated bus
keeps its real timing in both profiles (reply latency, 1 Mbit/s frame times, 6 ms tactile
acquisition); the fast profile only shortens the wake-up and HI.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from contextlib import ExitStack
from typing import Any

import can
from graspio.drivers.barrett_hand import BarrettHand
from graspio.drivers.clock import REAL_CLOCK
from graspio.emulators.firmware.barrett_bus import barrett_bus
from graspio.emulators.hosts.can_interface import publish_can, unpublish_can
from graspio.protocols import barrett_puck as puck
from graspio.tools.console import progress
from graspio.tools.daemons import EmulatorDaemon

IN_PROCESS_CHANNEL = "bench-barrett"


def _rate(call: Callable[[], object], seconds: float) -> tuple[int, float]:
    for _ in range(5):  # warm-up: queues, tactile pipeline
        call()
    count = 0
    start = now = REAL_CLOCK.now()
    while now < start + seconds:
        call()
        count += 1
        now = REAL_CLOCK.now()
    return count, now - start


class _TactileFreshness:
    """Counts new tactile sets (a pad's timestamp changed) and the oldest set handed out."""

    def __init__(self) -> None:
        self.sets = 0
        self.max_age_s = 0.0
        self._last: dict[int, float] = {}

    def observe(self, pads: tuple[Any, ...]) -> None:
        for index, pad in enumerate(pads):
            if pad is None:
                continue
            if self._last.get(index) != pad.timestamp_s:
                self._last[index] = pad.timestamp_s
                self.sets += 1
            self.max_age_s = max(self.max_age_s, pad.age_s)


def codec_frames_per_s(seconds: float) -> float:
    """Encode and decode a hand's worth of frames: positions, properties, tactile, F/T."""
    position = puck.encode_position(100_000, 40_000)
    spread = puck.encode_position(-2)
    reply = puck.encode_set(25, 2000, wide=False)
    tactile = puck.encode_full_tactile(list(range(0, 24 * 100, 100)))
    force = puck.encode_ft_force((256, -512, 1024))
    frames = 0
    start = now = time.perf_counter()
    while now < start + seconds:
        for _ in range(100):
            puck.decode_position(position)
            puck.decode_position(spread)
            puck.decode_property(reply)
            assembler = puck.FullTactileAssembler()
            for frame in tactile:
                assembler.feed(frame)
            puck.decode_ft_force(force)
            puck.encode_position(100_000, 40_000)
        frames += 100 * 10
        now = time.perf_counter()
    return frames / (now - start)


def measure(args: argparse.Namespace) -> dict[str, Any]:
    totals = {name: [0, 0.0] for name in ("in_process", "slcan_positions", "slcan_all")}
    with ExitStack() as stack:
        publish_can(IN_PROCESS_CHANNEL, barrett_bus(timing="fast", start_s=time.monotonic()))
        stack.callback(unpublish_can, IN_PROCESS_CHANNEL)
        local = BarrettHand(can.Bus(interface="graspio", channel=IN_PROCESS_CHANNEL), owns_bus=True)
        stack.callback(local.close)
        daemon = stack.enter_context(EmulatorDaemon(["barrett", "--timing", "fast"]))
        remote = BarrettHand(
            can.Bus(interface="slcan", channel=daemon.port, sleep_after_open=0, bitrate=1_000_000),
            owns_bus=True,
        )
        stack.callback(remote.close)
        for hand in (local, remote):
            hand.open()
            hand.activate()
        fresh = _TactileFreshness()

        def all_sensors() -> object:
            state = remote.update()
            fresh.observe(state.tactile)
            return state

        calls: dict[str, Callable[[], object]] = {
            "in_process": lambda: local.update(strain=False, tactile=False, ft=False),
            "slcan_positions": lambda: remote.update(strain=False, tactile=False, ft=False),
            "slcan_all": all_sensors,
        }
        for round_index in range(args.rounds):
            for name, call in calls.items():
                count, elapsed = _rate(call, args.seconds)
                totals[name][0] += count
                totals[name][1] += elapsed
            progress(
                f"round {round_index + 1}/{args.rounds}: "
                + ", ".join(f"{k} {v[0] / v[1]:.0f} Hz" for k, v in totals.items())
            )
        last = remote.update()
    rates = {name: count / elapsed for name, (count, elapsed) in totals.items()}
    return {
        "positions_hz_in_process": rates["in_process"],
        "positions_hz_slcan": rates["slcan_positions"],
        "all_sensors_hz_slcan": rates["slcan_all"],
        "codec_frames_per_s": codec_frames_per_s(args.seconds),
        "targets": {
            "positions_hz_in_process": {"at_least": 1000},
            "positions_hz_slcan": {"at_least": 250},
            "all_sensors_hz_slcan": {"at_least": 125},
        },
        # The pads take 6 ms to acquire, then 20 frames cross the bus: each pad's newest complete
        # set is returned with its age, so snapshots can outpace fresh tactile sets.
        "tactile_sets_per_s_per_pad_slcan": fresh.sets / totals["slcan_all"][1] / 4,
        "tactile_max_age_ms_slcan": 1000.0 * fresh.max_age_s,
        "tactile_pads_in_last_snapshot": sum(1 for pad in last.tactile if pad is not None),
        "wrench_in_last_snapshot": last.wrench is not None,
        "rounds": args.rounds,
        "seconds_per_measurement_per_round": args.seconds,
    }
