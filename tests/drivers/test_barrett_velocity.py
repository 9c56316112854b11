"""BarrettHand joint velocities behind the Hand interface, against the emulated pucks in lock-step.

A velocity holds until it is renewed or its deadline passes; the pucks have no velocity
watchdog, so the driver holds a lapsed digit (MODE 3) on its next command or read. Every value
is checked before the first frame, and nothing is sent before activation.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import pytest
from graspio.drivers.barrett_hand import BarrettHand
from graspio.drivers.errors import CommandRangeError, NotActiveError
from graspio.drivers.interfaces import Hand, HandDigit
from graspio.protocols.barrett_properties import Mode, motor_table
from graspio.protocols.barrett_puck import PropertyGet, PropertySet, decode_property
from graspio.protocols.can_frame import CanFrame

F1, F2, F3, SPREAD = HandDigit.F1, HandDigit.F2, HandDigit.F3, HandDigit.SPREAD
TABLE = motor_table(175)
COUNTS_MS_PER_RAD_S = 125 * 4096 / (2 * math.pi) / 1000  # inner link, 81.5 counts/ms per rad/s


def _messages(frames: list[CanFrame]) -> list[tuple[int, object]]:
    out: list[tuple[int, object]] = []
    for frame in frames:
        if frame.data:
            out.append((frame.arbitration_id, decode_property(frame.data)))
    return out


def _mode_sets(frames: list[CanFrame]) -> list[tuple[int, int]]:
    return [
        (can_id, m.value)
        for can_id, m in _messages(frames)
        if isinstance(m, PropertySet) and m.prop == TABLE.id("MODE")
    ]


def _active(rig: Any) -> BarrettHand:
    hand = BarrettHand(rig.bus, clock=rig.clock)
    hand.open()
    hand.activate()
    return hand


def test_the_interface_carries_velocity_and_the_driver_streams_it(make_barrett_rig: Any) -> None:
    rig = make_barrett_rig()
    driver = _active(rig)
    hand: Hand = driver  # mypy checks the Protocol
    start = hand.update().fingers[0].position_count
    hand.set_velocity_rad_s({F1: 0.5}, deadline_s=1.0)
    rig.clock.sleep(0.4)
    moved = hand.update().fingers[0].position_count - start
    assert rig.device.nodes[11].mode == Mode.VELOCITY
    assert moved == pytest.approx(round(0.5 * COUNTS_MS_PER_RAD_S) * 400, rel=0.05)
    driver.close()


@pytest.mark.parametrize(
    ("velocities", "kwargs"),
    [
        ({F1: 10.0}, {"deadline_s": 0.5}),  # above the pucks' 500 counts/ms
        ({SPREAD: math.nan}, {"deadline_s": 0.5}),
        ({F1: math.inf}, {"deadline_s": 0.5}),
        ({F1: True}, {"deadline_s": 0.5}),
        ({7: 0.1}, {"deadline_s": 0.5}),
        ({}, {"deadline_s": 0.5}),
        ({F1: 0.1}, {"deadline_s": 0.0}),
        ({F1: 0.1}, {"deadline_s": -1.0}),
        ({F1: 0.1}, {"deadline_s": math.nan}),
        ({F1: 0.1}, {"deadline_s": math.inf}),
        ({F1: 0.1}, {"deadline_s": 61.0}),
        ({F1: 0.1}, {"deadline_s": "1"}),
        ({F1: 0.1}, {"deadline_s": 0.5, "limit_rad_s": -1.0}),
        ({F1: 0.1}, {"deadline_s": 0.5, "torque": 9999}),
    ],
)
def test_out_of_range_velocities_are_refused_before_any_frame(
    make_barrett_rig: Any, velocities: dict[Any, Any], kwargs: dict[str, Any]
) -> None:
    rig = make_barrett_rig()
    hand = _active(rig)
    # A velocity on F3 has lapsed: even its hold is not sent for a refused command.
    hand.set_velocity_rad_s({F3: 0.2}, deadline_s=0.05)
    rig.clock.sleep(0.2)
    sent = len(rig.recorder.sent)
    with pytest.raises(CommandRangeError):
        hand.set_velocity_rad_s(velocities, **kwargs)
    with pytest.raises(CommandRangeError):
        hand.set_velocity_counts({F1: 10}, deadline_s=-1.0)
    assert len(rig.recorder.sent) == sent
    hand.close()


def test_velocities_are_refused_before_activation(make_barrett_rig: Any) -> None:
    rig = make_barrett_rig()
    hand = BarrettHand(rig.bus, clock=rig.clock)
    hand.open()
    hand.configure()
    sent = len(rig.recorder.sent)
    with pytest.raises(NotActiveError):
        hand.set_velocity_rad_s({F1: 0.2}, deadline_s=0.5)
    with pytest.raises(NotActiveError):
        hand.set_velocity_counts({F2: 10}, deadline_s=0.5)
    assert len(rig.recorder.sent) == sent
    assert all(rig.device.nodes[p].mode != Mode.VELOCITY for p in (11, 12, 13, 14))
    hand.activate()
    hand.deactivate()
    with pytest.raises(NotActiveError):
        hand.set_velocity_rad_s({F1: 0.2}, deadline_s=0.5)
    hand.close()


def test_a_velocity_not_renewed_is_held_by_the_next_read(make_barrett_rig: Any) -> None:
    rig = make_barrett_rig()
    hand = _active(rig)
    hand.set_velocity_rad_s({F2: 0.5}, deadline_s=0.2)
    rig.clock.sleep(0.1)
    hand.update()
    assert rig.device.nodes[12].mode == Mode.VELOCITY  # not yet lapsed: still moving
    rig.clock.sleep(0.2)  # past the deadline, and the host silent
    mark = len(rig.recorder.sent)
    held = hand.update()
    sent = rig.recorder.sent_frames()[mark:]
    assert _mode_sets(sent) == [(12, Mode.PID)]
    # The hold went out before the position requests of the snapshot.
    messages = _messages(sent)
    assert isinstance(messages[0][1], PropertySet)
    assert any(isinstance(m, PropertyGet) for _, m in messages[1:])
    assert rig.device.nodes[12].mode == Mode.PID
    rig.clock.sleep(0.3)
    assert hand.update().fingers[1].position_count == held.fingers[1].position_count
    assert _mode_sets(rig.recorder.sent_frames()[mark + len(sent) :]) == []  # held once
    hand.close()


def test_a_renewed_velocity_keeps_moving_and_each_digit_has_its_own_deadline(
    make_barrett_rig: Any,
) -> None:
    rig = make_barrett_rig()
    hand = _active(rig)
    hand.set_velocity_counts({F3: 20}, deadline_s=2.0)
    positions = []
    for _ in range(8):  # F1 renewed every 100 ms with a 150 ms deadline
        hand.set_velocity_rad_s({F1: 0.4}, deadline_s=0.15)
        rig.clock.sleep(0.1)
        positions.append(hand.update().fingers[0].position_count)
        assert rig.device.nodes[11].mode == Mode.VELOCITY
    assert all(b > a for a, b in itertools.pairwise(positions))
    rig.clock.sleep(0.2)
    hand.update()
    assert rig.device.nodes[11].mode == Mode.PID  # F1 lapsed
    assert rig.device.nodes[13].mode == Mode.VELOCITY  # F3's deadline is later
    rig.clock.sleep(1.0)
    hand.update()
    assert rig.device.nodes[13].mode == Mode.PID
    hand.close()


def test_a_velocity_lapses_while_the_driver_waits_for_another_digit(make_barrett_rig: Any) -> None:
    rig = make_barrett_rig()
    hand = _active(rig)
    v = round(0.5 * COUNTS_MS_PER_RAD_S)
    hand.set_velocity_rad_s({F1: 0.5}, deadline_s=0.1)
    start = rig.clock.now()
    hand.move_counts({F2: 60_000})  # a wait of well over 0.1 s, polling MODE
    assert rig.clock.now() - start > 0.3
    assert rig.device.nodes[11].mode == Mode.PID
    f1 = hand.update().fingers[0].position_count
    poll_ms = hand.settings.poll_interval_s * 1000
    assert v * 100 <= f1 <= v * (100 + poll_ms + 20)  # held within a poll of its deadline
    hand.close()


def test_a_later_command_replaces_the_velocity_and_its_deadline(make_barrett_rig: Any) -> None:
    rig = make_barrett_rig()
    hand = _active(rig)
    hand.set_velocity_rad_s({F1: 0.3, F2: 0.3}, deadline_s=0.2)
    hand.stop([F1])
    hand.move_counts({F2: 10_000}, hold=True)
    mark = len(rig.recorder.sent)
    rig.clock.sleep(0.5)
    hand.update()
    assert _mode_sets(rig.recorder.sent_frames()[mark:]) == []  # nothing left to lapse
    assert rig.device.nodes[12].mode == Mode.PID
    assert hand.update().fingers[1].position_count == pytest.approx(10_000, abs=1)
    hand.close()
