"""The REMODEL tactile finger's PIC16F19176 firmware: 5 x 5 taxels answered on one-letter polls.

specs/README.md (REMODEL) settles reference §3.1: ``a`` -> 50 bytes (per taxel ADRESL, ADRESH),
``b`` -> ``F001``, ``c`` -> 25, any other byte ignored. The published ``main2.c`` answers *every*
byte with data and has no ``b``/``c``; ``answer_any_byte=True`` emulates that firmware.

Timing (reference profile): a byte is 10 us on the 1 Mbaud line (8N1). A poll is taken when its
byte has arrived; the firmware then converts the 25 channels one after another and sends each
result's two bytes before the next conversion (it waits for TX done per byte), so a frame is
25 x (conversion + 2 byte times) = 0.9 ms with a 16 us conversion (12-bit ADC, TAD = 1 us at
Fosc/32, acquisition time 0). The frame is released whole when its last byte has crossed the
line (the host reads all 50 bytes anyway). Polls that arrive while a frame is going out wait in
the 8-byte receive buffer (bytes past it are lost, counted in `rx_overruns`).

Sensor model (an assumption until measured curves replace it): an optoelectronic taxel reads
``rest_counts`` unloaded and ``counts_per_kpa`` per kPa of contact pressure (negative: pressing
the cap shades the photodetector), plus Gaussian noise of ``noise_counts``, clipped to 12 bits.
The plant is sampled once per frame, when the first conversion starts.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, replace

from graspio.emulators.device import BufferStats, OutputQueue, ReceiveRing
from graspio.emulators.remodel_plants import NoContactTaxelPlant, TaxelPlant
from graspio.emulators.timing import FAST_FACTOR, select_profile
from graspio.protocols.remodel import (
    BAUD,
    BYTE_BITS,
    POLL_COUNT,
    POLL_DATA,
    POLL_ID,
    TACTILE_COLS,
    TACTILE_ID,
    TACTILE_ROWS,
    TACTILE_TAXELS,
    TAXEL_MAX,
    encode_count,
    encode_tactile_reply,
)

__all__ = [
    "RX_BUFFER_BYTES",
    "RemodelTactileFirmware",
    "TactileTiming",
    "remodel_tactile",
    "tactile_timing",
]

RX_BUFFER_BYTES = 8
"""The MCC EUSART driver's receive ring buffer."""
OUTPUT_CAPACITY = 1024
"""Replies waiting for the host (bytes): the firmware answers one poll at a time, so at most
one reply is on the line; the rest is what the host has not collected."""


@dataclass(frozen=True)
class TactileTiming:
    byte_s: float = BYTE_BITS / BAUD
    """One byte on the line (s)."""
    adc_conversion_s: float = 16e-6
    """One 12-bit conversion, TAD 1 us (s)."""

    @property
    def frame_s(self) -> float:
        """From a poll taken to the last byte of its 50-byte reply on the line (s)."""
        return TACTILE_TAXELS * (self.adc_conversion_s + 2 * self.byte_s)


REFERENCE_TIMING = TactileTiming()
FAST_TIMING = replace(
    REFERENCE_TIMING,
    byte_s=REFERENCE_TIMING.byte_s / FAST_FACTOR,
    adc_conversion_s=REFERENCE_TIMING.adc_conversion_s / FAST_FACTOR,
)
TIMING_PROFILES = {"reference": REFERENCE_TIMING, "fast": FAST_TIMING}


def tactile_timing(profile: str | TactileTiming) -> TactileTiming:
    """``"reference"``, ``"fast"`` (durations / 10) or a `TactileTiming`; `CommandRangeError`
    (a ValueError) naming the profiles otherwise."""
    return select_profile(profile, TIMING_PROFILES, TactileTiming)


class RemodelTactileFirmware:
    """The tactile finger as a `ByteDevice`; ``start_s`` is power-up on the host's clock."""

    def __init__(
        self,
        *,
        plant: TaxelPlant | None = None,
        timing: str | TactileTiming = "reference",
        start_s: float = 0.0,
        rest_counts: float = 3000.0,
        counts_per_kpa: float = -10.0,
        noise_counts: float = 1.0,
        seed: int = 0,
        answer_any_byte: bool = False,
    ) -> None:
        self.plant: TaxelPlant = NoContactTaxelPlant() if plant is None else plant
        self.timing = tactile_timing(timing)
        self.rest_counts = rest_counts
        self.counts_per_kpa = counts_per_kpa
        self.noise_counts = noise_counts
        self.answer_any_byte = answer_any_byte
        self._rng = random.Random(seed)
        self._rx = ReceiveRing(RX_BUFFER_BYTES, self.timing.byte_s)
        self._busy_until = start_s
        self._now = start_s
        self._out = OutputQueue(OUTPUT_CAPACITY)
        self.frames_sent = 0

    # -- the sensor model ------------------------------------------------------------------------

    def counts(self, t_s: float) -> tuple[tuple[int, ...], ...]:
        """The 5 x 5 ADC counts a conversion at ``t_s`` gives (draws noise)."""
        pressure = self.plant.taxel_pressure_kpa(t_s)
        if len(pressure) != TACTILE_ROWS or any(len(r) != TACTILE_COLS for r in pressure):
            raise ValueError(f"the taxel plant gave a map that is not {TACTILE_ROWS} x 5")
        rows = []
        for row in pressure:
            values = []
            for p in row:
                noise = self._rng.gauss(0.0, self.noise_counts) if self.noise_counts > 0 else 0.0
                raw = self.rest_counts + self.counts_per_kpa * p + noise
                values.append(min(max(round(raw), 0), TAXEL_MAX))
            rows.append(tuple(values))
        return tuple(rows)

    @property
    def line_baud(self) -> int:
        """The finger's 1 Mbaud UART (`graspio.protocols.remodel.BAUD`)."""
        return BAUD

    # -- ByteDevice ------------------------------------------------------------------------------

    def advance_to(self, now_s: float) -> None:
        while self._rx:
            arrived_s, byte = self._rx.peek()
            start_s = max(arrived_s, self._busy_until)
            if start_s > now_s:
                break
            self._rx.pop()
            self._serve(byte, start_s)
        self._now = max(self._now, now_s)

    def receive(self, data: bytes, now_s: float) -> None:
        self.advance_to(now_s)
        self._rx.push(data, now_s)

    @property
    def rx_overruns(self) -> int:
        """Bytes lost to a full receive buffer."""
        return self._rx.dropped_bytes

    def buffer_stats(self, now_s: float) -> BufferStats:
        return BufferStats.of(self._rx, self._out, now_s)

    def read_output(self, now_s: float) -> bytes:
        self.advance_to(now_s)
        return self._out.pop_due(now_s)

    def next_event_s(self) -> float | None:
        times = []
        ready = self._out.next_ready_s()
        if ready is not None:
            times.append(ready)
        if self._rx:
            times.append(max(self._rx.peek()[0], self._busy_until))
        return min(times) if times else None

    # -- the main loop ---------------------------------------------------------------------------

    def _serve(self, byte: int, start_s: float) -> None:
        letter = bytes((byte,))
        if letter == POLL_DATA or self.answer_any_byte:
            reply = encode_tactile_reply(self.counts(start_s))
            done_s = start_s + self.timing.frame_s
            self.frames_sent += 1
        elif letter == POLL_ID:
            reply = TACTILE_ID
            done_s = start_s + len(reply) * self.timing.byte_s
        elif letter == POLL_COUNT:
            reply = encode_count(TACTILE_TAXELS)
            done_s = start_s + self.timing.byte_s
        else:
            return  # other bytes are ignored
        self._out.put(done_s, reply)
        self._busy_until = done_s


def remodel_tactile(
    *,
    plant: TaxelPlant | None = None,
    timing: str | TactileTiming = "reference",
    start_s: float = 0.0,
    noise_counts: float = 1.0,
    seed: int = 0,
    answer_any_byte: bool = False,
) -> RemodelTactileFirmware:
    """The tactile finger, by its sensors-contract.md name (the sensor model at its defaults)."""
    return RemodelTactileFirmware(
        plant=plant,
        timing=timing,
        start_s=start_s,
        noise_counts=noise_counts,
        seed=seed,
        answer_any_byte=answer_any_byte,
    )
