"""The fingertip proximity board of paper 000 (PIC18F4550, three fingers x four Vishay TCND5000
emitter/receiver pairs) over its framed serial stream (specs/framed-sensor-streams.md §3).

Each cycle the board reads all four receivers of a finger with every emitter off (ambient), then
with emitters 1-4 lit in turn. A `ProximitySample` carries, per finger present, the signal lit
minus ambient as a 4 x 4 array [emitter, receiver], its diagonal (the primaries: paper 000 uses
those of sensors 1-3 for pose) and the crosstalk, plus the raw readings and saturation flags.

    board = ProximityBoard("/dev/ttyACM0")          # or a pty daemon's link, or graspio://...
    board.open(); board.configure(emitter_current=200); board.activate(rate_hz=500)
    sample = board.read()                           # the next frame, in order, bounded
    board.close()
"""

from __future__ import annotations

from typing import TypeVar

import numpy as np
from graspio.drivers import checks
from graspio.drivers.errors import FrameError
from graspio.drivers.framed_board import FramedBoard
from graspio.drivers.framed_link import (
    DEFAULT_BAUD,
    IDLE_ABANDON_S,
    RESPONSE_TIMEOUT_S,
    QueuedFrame,
)
from graspio.drivers.interfaces import Clock, LifecycleState, ProximityFinger, ProximitySample
from graspio.protocols.framed_messages import (
    BOARD_ID_PROXIMITY,
    PROXIMITY_AMBIENT_HIGH,
    PROXIMITY_CONFIG,
    PROXIMITY_DEFAULT_RATE_HZ,
    PROXIMITY_FLAG_AMBIENT_HIGH,
    PROXIMITY_FLAG_SATURATED,
    PROXIMITY_MAX_RATE_HZ,
    PROXIMITY_SATURATED,
    Info,
    MessageType,
    ProximityConfigKey,
    ProximityFrame,
    ProximityInfo,
)
from graspio.protocols.framed_stream import OVERHEAD_BYTES
from numpy.typing import NDArray

__all__ = ["ProximityBoard"]

_Int = TypeVar("_Int", np.int16, np.uint16)

_CURRENT = PROXIMITY_CONFIG[ProximityConfigKey.EMITTER_CURRENT]
_MASK = PROXIMITY_CONFIG[ProximityConfigKey.FINGER_MASK]


def _read_only(array: NDArray[_Int]) -> NDArray[_Int]:
    array.setflags(write=False)
    return array


def _fingers_of(mask: int) -> list[int]:
    return [bit + 1 for bit in range(8) if mask >> bit & 1]


class ProximityBoard(FramedBoard[ProximitySample]):
    """One proximity board on a serial port (921600 8N1); see the module docstring."""

    BOARD_ID = BOARD_ID_PROXIMITY
    KIND = "proximity board"
    STREAM_TYPE = MessageType.PROXIMITY_FRAME
    DEFAULT_MAX_RATE_HZ = PROXIMITY_MAX_RATE_HZ

    def __init__(
        self,
        port: str,
        *,
        clock: Clock | None = None,
        baudrate: int = DEFAULT_BAUD,
        rate_hz: int = PROXIMITY_DEFAULT_RATE_HZ,
        emitter_current: int = _CURRENT.default,
        finger_mask: int = _MASK.default,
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
        self._emitter_current = _check_current(emitter_current)
        self._finger_mask = _check_mask(finger_mask)
        self._board: ProximityInfo | None = None
        self._latest: ProximitySample | None = None

    # -- configuration -------------------------------------------------------------------------

    @property
    def emitter_current(self) -> int:
        return self._emitter_current

    @property
    def finger_mask(self) -> int:
        return self._finger_mask

    @property
    def board(self) -> ProximityInfo:
        """The board-specific INFO (fingers, emitters, receivers, ADC bits, max rate)."""
        self.info  # noqa: B018 - raises if not opened
        assert self._board is not None
        return self._board

    def configure(
        self, *, emitter_current: int | None = None, finger_mask: int | None = None
    ) -> None:
        """Send emitter current (0..255) and finger mask (0x01..0x07) to the board (SET_CONFIG);
        values not given keep the constructor's (or the last ones set)."""
        current = (
            self._emitter_current if emitter_current is None else _check_current(emitter_current)
        )
        mask = self._finger_mask if finger_mask is None else _check_mask(finger_mask)
        # Checked first, stored only once the board took them: a refused call changes nothing.
        self._configure_with(lambda: self._send_config(current, mask))
        self._emitter_current, self._finger_mask = current, mask

    def set_emitter_current(self, value: int) -> None:
        """Change the emitter current now; while streaming it applies from the next cycle."""
        value = _check_current(value)
        self._set_config(ProximityConfigKey.EMITTER_CURRENT, value)
        self._emitter_current = value

    def set_finger_mask(self, mask: int) -> None:
        """Change which fingers are sampled; while streaming from the next cycle."""
        mask = _check_mask(mask)
        self._set_config(ProximityConfigKey.FINGER_MASK, mask)
        self._finger_mask = mask
        if self.lifecycle_state is LifecycleState.ACTIVE:
            self._line_load(self.rate_hz)

    def bytes_per_cycle(self) -> int:
        return OVERHEAD_BYTES + 8 + 25 * len(_fingers_of(self._finger_mask))

    def _apply_config(self) -> None:
        self._send_config(self._emitter_current, self._finger_mask)

    def _send_config(self, emitter_current: int, finger_mask: int) -> None:
        self._set_config(ProximityConfigKey.EMITTER_CURRENT, emitter_current)
        self._set_config(ProximityConfigKey.FINGER_MASK, finger_mask)

    def _read_info(self, info: Info) -> int:
        self._board = ProximityInfo.decode(info.board_bytes)
        return int(self._board.max_rate_hz)

    # -- reading -------------------------------------------------------------------------------

    @property
    def latest(self) -> ProximitySample | None:
        """The newest sample delivered so far (no I/O)."""
        return self._latest

    def poll(self) -> ProximitySample | None:
        """`read_all`, keeping only the newest sample (None when nothing new arrived)."""
        samples = self.read_all()
        return samples[-1] if samples else None

    def _delivered(self, sample: ProximitySample) -> None:
        self._latest = sample

    def _decode(self, queued: QueuedFrame) -> ProximitySample:
        frame = ProximityFrame.decode(queued.frame.payload)
        numbers = _fingers_of(frame.finger_mask)
        values = np.asarray(frame.values)
        if values.ndim != 3 or values.shape[0] != len(numbers) or values.shape[1] < 2:
            raise FrameError(f"proximity values of shape {values.shape} for mask {numbers}")
        fingers = tuple(_finger(number, values[i]) for i, number in enumerate(numbers))
        return ProximitySample(
            t_us=frame.t_us,
            timestamp_s=queued.timestamp_s,
            seq=queued.frame.seq,
            lost_frames=queued.lost_frames,
            finger_mask=frame.finger_mask,
            fingers=fingers,
            saturated=bool(frame.flags & PROXIMITY_FLAG_SATURATED),
            ambient_high=bool(frame.flags & PROXIMITY_FLAG_AMBIENT_HIGH),
        )


def _finger(number: int, readings: NDArray[np.uint16]) -> ProximityFinger:
    """One finger's (slots, receivers) readings: slot 0 ambient, slots 1.. emitters 1.."""
    ambient = readings[0].astype(np.uint16)
    lit = readings[1:].astype(np.uint16)
    signal = lit.astype(np.int16) - ambient.astype(np.int16)
    crosstalk = signal.copy()
    np.fill_diagonal(crosstalk, 0)
    return ProximityFinger(
        finger=number,
        signal=_read_only(signal),
        primaries=_read_only(np.diagonal(signal).copy()),
        crosstalk=_read_only(crosstalk),
        lit=_read_only(lit),
        ambient=_read_only(ambient),
        saturated=bool((readings >= PROXIMITY_SATURATED).any()),
        ambient_high=bool((ambient > PROXIMITY_AMBIENT_HIGH).any()),
    )


def _check_current(value: object) -> int:
    return checks.integral_in_range("emitter_current", value, _CURRENT.low, _CURRENT.high)


def _check_mask(mask: object) -> int:
    return checks.integral_in_range("finger_mask", mask, _MASK.low, _MASK.high)
