"""The BarrettHand's read path: one ``read`` = as few bus round trips as the protocol allows.

Order of one read (barrett-can.md §4-§6, libbarrett ``Hand::update``):

0. frames already received are queued, so the queues can be cleared of stale replies;
1. the tactile pipeline takes finished pad sets and re-requests idle pads first, so their 6 ms
   acquisition overlaps everything below (`graspio.drivers.barrett_tactile`);
2. one group GET P to the hand (0x405): four position replies on group 3;
3. one group GET SG: four strain replies on group 6, the gauged fingers' kept (directed GETs
   to the gauged pucks when the hand does not answer group 5);
4. GET FT to node 8: forces on group 10, torques on group 11;
5. collect, in bus-arbitration order, against one deadline; then service the pads again.

The request frames are built once; stale replies are dropped before each request. A missing
awaited reply is a `DeviceTimeoutError` naming the puck and property, an awaited reply of the
wrong length a `FrameError` (the same frame on an id nothing waits for is counted, not raised).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

import can
from graspio.drivers import checks
from graspio.drivers.barrett_bus import PuckLink, property_reply_id
from graspio.drivers.barrett_state import finger_state, spread_state, wrench
from graspio.drivers.barrett_tactile import PAD_COUNT, TactilePipeline
from graspio.drivers.errors import DeviceTimeoutError, FrameError
from graspio.drivers.interfaces import HandState, TactilePad, Wrench
from graspio.protocols.barrett_properties import FT_TABLE, PropertyTable
from graspio.protocols.barrett_puck import (
    FT_ID,
    Group,
    decode_ft_force,
    decode_ft_torque,
    decode_position,
    encode_get,
    pack_id,
)

__all__ = ["HAND_GROUP_ID", "HandReader"]

HAND_GROUP_ID = pack_id(0, int(Group.HAND), group=True)  # 0x405


def requests_for(
    prop: int, pucks: Sequence[int], hand: Sequence[int], group_ok: bool
) -> list[can.Message]:
    """One group frame when ``pucks`` is the whole hand and it answers group 5, else one each."""
    data = encode_get(prop)
    if group_ok and tuple(pucks) == tuple(hand):
        return [PuckLink.message(HAND_GROUP_ID, data)]
    return [PuckLink.message(puck, data) for puck in pucks]


class HandReader:
    """Prebuilt requests, the reply queues they fill, and the tactile pipeline."""

    def __init__(
        self,
        link: PuckLink,
        hand: Sequence[int],
        table: PropertyTable,
        *,
        group_ok: bool,
        strain_pucks: Sequence[int],
        tactile_pucks: Sequence[int],
        ft: bool,
        reply_timeout_s: float,
        tactile_timeout_s: float,
        breakaway_counts: int,
    ) -> None:
        self._link = link
        self._clock = link.clock
        self._hand = tuple(hand)
        self.reply_timeout_s = reply_timeout_s
        self.breakaway_counts = breakaway_counts
        self._p_requests = requests_for(table.id("P"), hand, hand, group_ok)
        self._p_queues = [link.expect(pack_id(p, int(Group.POSITION), group=True)) for p in hand]
        # Every puck answers a group GET SG (the spread reads 0): with the group, take all four
        # replies and keep the gauges; without it, ask the gauged pucks one by one.
        self._sg_prop = table.id("SG")
        self._has_sg = bool(strain_pucks)
        asked = self._hand if group_ok else tuple(strain_pucks)
        self._sg_requests = requests_for(self._sg_prop, asked, hand, group_ok)
        self._sg_replies: list[tuple[int, deque[bytes], int]] = [
            (p, link.expect(property_reply_id(p)), self._hand.index(p) if p in strain_pucks else -1)
            for p in asked
        ]
        self._sg_queues = [queue for _, queue, _ in self._sg_replies]
        self.has_ft = ft
        self._ft_request = PuckLink.message(FT_ID, encode_get(FT_TABLE.id("FT")))
        self._force_queue = link.expect(pack_id(FT_ID, int(Group.FT_FORCE), group=True))
        self._torque_queue = link.expect(pack_id(FT_ID, int(Group.FT_TORQUE), group=True))
        self.tactile: TactilePipeline | None = None
        if tactile_pucks and "TACT" in table:
            pads = [(self._hand.index(p), p) for p in tactile_pucks]
            everyone = tuple(tactile_pucks) == self._hand and group_ok
            self.tactile = TactilePipeline(
                link,
                pads,
                table.id("TACT"),
                group_id=HAND_GROUP_ID if everyone else None,
                timeout_s=tactile_timeout_s,
            )
        self._no_pads: tuple[TactilePad | None, ...] = (None,) * PAD_COUNT
        self.last_wrench: Wrench | None = None

    def read(
        self,
        *,
        strain: bool = True,
        tactile: bool = True,
        ft: bool = True,
        tactile_max_age_s: float | None = None,
    ) -> HandState:
        if tactile_max_age_s is not None:
            checks.finite_non_negative("tactile_max_age_s", tactile_max_age_s)
        link, clock = self._link, self._clock
        pipeline = self.tactile if tactile else None
        link.drain()  # what came before the requests is stale (cleared below), never an answer
        if pipeline is not None:
            pipeline.service(clock.now())
        link.clear(self._p_queues)
        for msg in self._p_requests:
            link.send(msg)
        strain = strain and self._has_sg
        if strain:
            link.clear(self._sg_queues)
            for msg in self._sg_requests:
                link.send(msg)
        ft = ft and self.has_ft
        if ft:
            link.clear((self._force_queue, self._torque_queue))
            link.send(self._ft_request)
        sampled = clock.now()
        deadline = sampled + self.reply_timeout_s

        positions: list[tuple[int, int | None]] = []
        for puck, queue in zip(self._hand, self._p_queues, strict=True):
            data = link.take(queue, deadline)
            if data is None:
                raise self._timeout(puck, "P")
            if len(data) != 3 and len(data) != 6:
                raise FrameError(
                    f"puck {puck} answered GET P with a DLC-{len(data)} frame {data.hex(' ')}; "
                    "position replies are DLC 3 or 6"
                )
            positions.append(decode_position(data))
            if pipeline is not None:  # a pad that finished meanwhile is asked again at once
                pipeline.service(clock.now())
        gauges: list[int | None] = [None] * len(self._hand)
        if strain:
            for puck, queue, index in self._sg_replies:
                value = link.take_property(queue, puck, self._sg_prop, "SG", deadline)
                if value is None:
                    raise self._timeout(puck, "SG")
                if index >= 0:
                    gauges[index] = value
                if pipeline is not None:
                    pipeline.service(clock.now())
        measured: Wrench | None = None
        if ft:
            measured = self._read_ft(deadline, sampled)
            self.last_wrench = measured
        if pipeline is not None:
            now = clock.now()
            pipeline.service(now)
            if tactile_max_age_s is not None:
                self._wait_tactile(pipeline, now - tactile_max_age_s)
        threshold = self.breakaway_counts
        (p1, j1), (p2, j2), (p3, j3), (ps, _) = positions
        return HandState(
            timestamp_s=sampled,
            fingers=(
                finger_state(p1, j1, gauges[0], threshold),
                finger_state(p2, j2, gauges[1], threshold),
                finger_state(p3, j3, gauges[2], threshold),
            ),
            spread=spread_state(ps),
            tactile=pipeline.pads(sampled) if pipeline is not None else self._no_pads,
            wrench=measured,
        )

    def _read_ft(self, deadline: float, sampled: float) -> Wrench:
        link = self._link
        force = link.take(self._force_queue, deadline)
        if force is None:
            raise self._timeout(FT_ID, "FT (forces, group 10)")
        torque = link.take(self._torque_queue, deadline)
        if torque is None:
            raise self._timeout(FT_ID, "FT (torques, group 11)")
        try:
            raw_force = decode_ft_force(force)
            raw_torque, status = decode_ft_torque(torque)
        except FrameError as exc:
            raise FrameError(f"F/T sensor (puck {FT_ID}) answered GET FT badly: {exc}") from exc
        return wrench(raw_force, raw_torque, status, sampled)

    def _wait_tactile(self, pipeline: TactilePipeline, since_s: float) -> None:
        """Keep reading until every pad has a set taken off the bus at or after ``since_s``."""
        link, clock = self._link, self._clock
        bound = pipeline.timeout_s + self.reply_timeout_s
        deadline = clock.now() + bound
        waiting = True
        while not pipeline.fresh_since(since_s):
            if not waiting:
                puck = pipeline.stale_puck(since_s)
                raise DeviceTimeoutError(
                    f"puck {puck} sent no complete tactile set (GET TACT: five frames to "
                    f"group 9) within {bound * 1e3:.3g} ms"
                )
            waiting = link.pump(deadline)
            pipeline.service(clock.now())

    def _timeout(self, puck: int, prop: str) -> DeviceTimeoutError:
        return DeviceTimeoutError(
            f"puck {puck} did not answer GET {prop} within {self.reply_timeout_s * 1e3:.3g} ms "
            f"on CAN bus {self._link.name}"
        )
