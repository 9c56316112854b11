"""A proximity board or tactile pads on --port: INFO, then one second of stream."""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable
from typing import Any

import pytest
from graspio.drivers.proximity_board import ProximityBoard
from graspio.drivers.tactile_pads import TactilePads

STREAM_S = 1.0
RATE_HZ = 100


@pytest.mark.hardware("proximity")
def test_proximity_info_and_one_second_of_stream(port: str) -> None:
    with ProximityBoard(port) as board:
        assert board.info.board_id == ProximityBoard.BOARD_ID
        board.activate(RATE_HZ)
        samples = _stream(board.read)
        assert samples, "no proximity frame in a second"
        seqs = [s.seq for s in samples]
        assert all(b != a for a, b in itertools.pairwise(seqs))  # frames, not repeats
        assert all(s.finger_mask for s in samples)
        assert board.stats.stream_frames >= len(samples)


@pytest.mark.hardware("tactile-pads")
def test_tactile_pads_info_and_one_second_of_stream(port: str) -> None:
    with TactilePads(port) as pads:
        assert pads.info.board_id == TactilePads.BOARD_ID
        pads.activate(RATE_HZ)
        samples = _stream(pads.read)
        assert samples, "no tactile frame in a second"
        assert all(s.taxels.shape == (11, 11) for s in samples)
        assert pads.stats.stream_frames >= len(samples)


def _stream(read: Callable[[float], Any]) -> list[Any]:
    samples = []
    end = time.monotonic() + STREAM_S
    while time.monotonic() < end:
        samples.append(read(1.0))
    return samples
