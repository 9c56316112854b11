"""``graspio bench sensors``: framed-stream decode throughput, proximity frames end to end, and
VL6180X ranges per second through each I2C bridge.

- Decode: FrameDecoder.feed over a buffer of proximity (92 B) and tactile (199 B) frames, with
  every payload unpacked into its numpy array, as bytes per second; the ratio is to a 1 Mbaud
  8N1 line (100 kB/s). Wall time and process CPU time are both reported: on a loaded machine
  the CPU figure is the codec's own cost.
- Proximity end to end: a ``graspio emulate proximity`` daemon (reference timing, its UART
  modelled at 921600 baud) streaming at the board's 500 Hz maximum for ``--stream-seconds``
  (10 s), read by the real driver through the pty: frames received and lost (SEQ gaps).
- VL6180X: single-shot ranges through a ``graspio emulate buspirate`` / ``usb-iss`` daemon
  (reference timing) with the real bridge and sensor drivers, ranges per second.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from graspio.drivers.i2c_buspirate import BusPirateI2C
from graspio.drivers.i2c_usbiss import UsbIssI2C
from graspio.drivers.interfaces import I2CBus
from graspio.drivers.proximity_board import ProximityBoard
from graspio.drivers.vl6180x import VL6180X
from graspio.protocols.framed_messages import MessageType, ProximityFrame, TactileFrame
from graspio.protocols.framed_stream import FrameDecoder, encode_frame
from graspio.tools.console import progress
from graspio.tools.daemons import EmulatorDaemon

LINE_BYTES_PER_S = 1_000_000 / 10  # 1 Mbaud, 8N1


def _stream_bytes(megabytes: float) -> bytes:
    rng = np.random.default_rng(0)
    chunks: list[bytes] = []
    size, seq = 0, 0
    while size < megabytes * 1e6:
        proximity = ProximityFrame.from_values(seq * 2000, rng.integers(0, 1024, (3, 5, 4)))
        tactile = TactileFrame.from_taxels(seq * 2000, seq % 2, rng.integers(0, 4096, (11, 11)))
        for kind, payload in (
            (MessageType.PROXIMITY_FRAME, proximity.encode()),
            (MessageType.TACTILE_FRAME, tactile.encode()),
        ):
            frame = encode_frame(kind, seq % 65536, payload)
            chunks.append(frame)
            size += len(frame)
            seq += 1
    return b"".join(chunks)


def decode_rate(seconds: float) -> tuple[float, float]:
    """(wall, cpu) bytes per second of frame finding, CRC and unpacking."""
    data = _stream_bytes(4.0)
    view = memoryview(data)
    decoders = {
        MessageType.PROXIMITY_FRAME: ProximityFrame.decode,
        MessageType.TACTILE_FRAME: TactileFrame.decode,
    }
    total = 0
    wall0, cpu0 = time.perf_counter(), time.process_time()
    while time.perf_counter() - wall0 < seconds:
        decoder = FrameDecoder()
        for start in range(0, len(data), 4096):
            for frame in decoder.feed(view[start : start + 4096]):
                decoders[MessageType(frame.type)](frame.payload)
        total += len(data)
    return total / (time.perf_counter() - wall0), total / (time.process_time() - cpu0)


def proximity_stream(seconds: float) -> dict[str, int]:
    with EmulatorDaemon(["proximity", "--surface-mm", "10"]) as daemon:
        board = ProximityBoard(daemon.port, rate_hz=500)
        board.open()
        try:
            board.activate(500)
            received = 0
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                board.read(1.0)
                received += 1
                received += len(board.read_all())
            board.deactivate()
            stats = board.stats
        finally:
            board.close()
    return {"received": received, "lost": stats.lost_frames + stats.overflowed_frames}


def _ranges(make_bus: Callable[[str], I2CBus], kind: str, seconds: float) -> float:
    with EmulatorDaemon([kind, "--target-mm", "50"]) as daemon:
        bus = make_bus(daemon.port)
        try:
            sensor = VL6180X(bus)
            sensor.init()
            sensor.range_single_shot()
            count = 0
            start = now = time.monotonic()
            while now < start + seconds:
                sensor.range_single_shot()
                count += 1
                now = time.monotonic()
        finally:
            bus.close()
    return count / (now - start)


def measure(args: argparse.Namespace) -> dict[str, Any]:
    wall, cpu = decode_rate(args.seconds)
    progress(f"decode: {wall / 1e6:.1f} MB/s wall, {cpu / 1e6:.1f} MB/s cpu")
    bridges: dict[str, float] = {}
    for kind, make in (("buspirate", BusPirateI2C), ("usb-iss", UsbIssI2C)):
        bridges[kind] = _ranges(make, kind, args.seconds)
        progress(f"vl6180x through {kind}: {bridges[kind]:.0f} ranges/s")
    progress(f"proximity: streaming 500 Hz for {args.stream_seconds:g} s ...")
    stream = proximity_stream(args.stream_seconds)
    progress(f"proximity: {stream['received']} frames, {stream['lost']} lost")
    return {
        "decode_ratio_to_1mbaud": wall / LINE_BYTES_PER_S,
        "decode_ratio_to_1mbaud_cpu": cpu / LINE_BYTES_PER_S,
        "decode_bytes_per_s": wall,
        "proximity_frames_lost_10s": stream["lost"],
        "proximity_frames_received": stream["received"],
        "proximity_stream_seconds": args.stream_seconds,
        "vl6180x_ranges_per_s": bridges,
        "targets": {
            "decode_ratio_to_1mbaud": {"at_least": 100},
            "proximity_frames_lost_10s": {"at_most": 0},
        },
    }
