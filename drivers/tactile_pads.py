"""The tactile pad controller of paper 003: one or two 11 x 11 piezoresistive pads (2 mm pitch)
on the fingertips of a two-finger gripper, 12-bit raw counts, over its framed serial stream
(specs/framed-sensor-streams.md §4).

Each cycle the board sends one TACTILE_FRAME per enabled pad, pad 0 first. `read` delivers them
one at a time in order; `poll` takes everything that has arrived and returns the newest frame of
each pad. The counts are raw: the pre-strain offset and the calibration are the caller's.

    pads = TactilePads("/dev/ttyACM1", rate_hz=50)
    pads.open(); pads.activate()
    left, right = pads.read(), pads.read()
    pads.close()
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from graspio.drivers import checks
from graspio.drivers.errors import FrameError
from graspio.drivers.framed_board import FramedBoard
from graspio.drivers.framed_link import (
    DEFAULT_BAUD,
    IDLE_ABANDON_S,
    RESPONSE_TIMEOUT_S,
    QueuedFrame,
)
from graspio.drivers.interfaces import Clock, TactileSample
from graspio.protocols.framed_messages import (
    BOARD_ID_TACTILE,
    TACTILE_CONFIG,
    TACTILE_DEFAULT_RATE_HZ,
    TACTILE_FLAG_SATURATED,
    TACTILE_MAX_RATE_HZ,
    Info,
    MessageType,
    TactileConfigKey,
    TactileFrame,
    TactileInfo,
)
from graspio.protocols.framed_stream import OVERHEAD_BYTES

__all__ = ["TactilePads"]

TACTILE_FRAME_BYTES = OVERHEAD_BYTES + 190
_PADS = TACTILE_CONFIG[TactileConfigKey.PADS_ENABLED]


class TactilePads(FramedBoard[TactileSample]):
    """One tactile pad controller on a serial port (921600 8N1); see the module docstring."""

    BOARD_ID = BOARD_ID_TACTILE
    KIND = "tactile pad controller"
    STREAM_TYPE = MessageType.TACTILE_FRAME
    DEFAULT_MAX_RATE_HZ = TACTILE_MAX_RATE_HZ

    def __init__(
        self,
        port: str,
        *,
        clock: Clock | None = None,
        baudrate: int = DEFAULT_BAUD,
        rate_hz: int = TACTILE_DEFAULT_RATE_HZ,
        pads_mask: int = _PADS.default,
        response_timeout_s: float = RESPONSE_TIMEOUT_S,
        idle_abandon_s: float = IDLE_ABANDON_S,
        queue_frames: int = 1024,
    ) -> None:
        super().__init__(
            port,
            clock=clock,
            baudrate=baudrate,
            rate_hz=rate_hz,
            response_timeout_s=response_timeout_s,
            idle_abandon_s=idle_abandon_s,
            queue_frames=queue_frames,
        )
        self._pads_mask = _check_mask(pads_mask)
        self._board: TactileInfo | None = None
        self._latest: dict[int, TactileSample] = {}

    # -- configuration -------------------------------------------------------------------------

    @property
    def pads_mask(self) -> int:
        return self._pads_mask

    @property
    def board(self) -> TactileInfo:
        """The board-specific INFO (pads, rows, cols, ADC bits, max rate)."""
        self.info  # noqa: B018 - raises if not opened
        assert self._board is not None
        return self._board

    def configure(self, *, pads_mask: int | None = None) -> None:
        """Send the enabled pads (bit mask 0x01..0x03) to the board (SET_CONFIG)."""
        mask = self._pads_mask if pads_mask is None else _check_mask(pads_mask)
        # Checked first, stored only once the board took it: a refused call changes nothing.
        self._configure_with(lambda: self._set_config(TactileConfigKey.PADS_ENABLED, mask))
        self._pads_mask = mask

    def set_pads_mask(self, mask: int) -> None:
        """Change the enabled pads now; while streaming from the next cycle."""
        mask = _check_mask(mask)
        self._set_config(TactileConfigKey.PADS_ENABLED, mask)
        self._pads_mask = mask

    def bytes_per_cycle(self) -> int:
        return TACTILE_FRAME_BYTES * bin(self._pads_mask).count("1")

    def _apply_config(self) -> None:
        self._set_config(TactileConfigKey.PADS_ENABLED, self._pads_mask)

    def _read_info(self, info: Info) -> int:
        self._board = TactileInfo.decode(info.board_bytes)
        return int(self._board.max_rate_hz)

    # -- reading -------------------------------------------------------------------------------

    @property
    def latest(self) -> Mapping[int, TactileSample]:
        """The newest sample of each pad delivered so far (no I/O)."""
        return MappingProxyType(dict(self._latest))

    def poll(self) -> Mapping[int, TactileSample]:
        """`read_all`, then the newest sample of each pad (`latest`)."""
        self.read_all()
        return self.latest

    def _delivered(self, sample: TactileSample) -> None:
        self._latest[sample.pad_id] = sample

    def _decode(self, queued: QueuedFrame) -> TactileSample:
        frame = TactileFrame.decode(queued.frame.payload)
        taxels = frame.taxels  # a fresh read-only array per frame
        if taxels.shape != (frame.rows, frame.cols):
            raise FrameError(f"taxels of shape {taxels.shape} for {frame.rows} x {frame.cols}")
        return TactileSample(
            pad_id=frame.pad_id,
            taxels=taxels,
            t_us=frame.t_us,
            timestamp_s=queued.timestamp_s,
            seq=queued.frame.seq,
            lost_frames=queued.lost_frames,
            saturated=bool(frame.flags & TACTILE_FLAG_SATURATED),
        )


def _check_mask(mask: object) -> int:
    return checks.integral_in_range("pads_mask", mask, _PADS.low, _PADS.high)
