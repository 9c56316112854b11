"""The one lifecycle: every transition allowed or refused, and the words of each refusal."""

from __future__ import annotations

import itertools

import pytest
from graspio.drivers.errors import LifecycleError, NotActiveError
from graspio.drivers.interfaces import LifecycleState
from graspio.drivers.lifecycle import ORDER, TRANSITIONS, LifecycleMachine

S = LifecycleState
ALLOWED = {
    (S.CLOSED, S.CLOSED),
    (S.CLOSED, S.OPEN),
    (S.OPEN, S.CONFIGURED),
    (S.OPEN, S.CLOSED),
    (S.CONFIGURED, S.CONFIGURED),
    (S.CONFIGURED, S.ACTIVE),
    (S.CONFIGURED, S.OPEN),
    (S.CONFIGURED, S.CLOSED),
    (S.ACTIVE, S.ACTIVE),
    (S.ACTIVE, S.CONFIGURED),
    (S.ACTIVE, S.OPEN),
    (S.ACTIVE, S.CLOSED),
}
PATH = {S.CLOSED: [], S.OPEN: [S.OPEN], S.CONFIGURED: [S.OPEN, S.CONFIGURED]}
PATH[S.ACTIVE] = [*PATH[S.CONFIGURED], S.ACTIVE]


def machine_in(state: LifecycleState) -> LifecycleMachine:
    life = LifecycleMachine("gripper 9")
    for step in PATH[state]:
        life.advance(step)
    assert life.state is state
    return life


@pytest.mark.parametrize(("start", "to"), list(itertools.product(S, S)))
def test_every_transition_is_allowed_or_refused_by_the_table(
    start: LifecycleState, to: LifecycleState
) -> None:
    life = machine_in(start)
    assert life.can_advance(to) is ((start, to) in ALLOWED)
    if (start, to) in ALLOWED:
        life.advance(to)
        assert life.state is to
    else:
        with pytest.raises(LifecycleError) as refused:
            life.advance(to)
        assert str(refused.value) == (
            f"gripper 9 cannot go from {start.value} to {to.value}; the order is {ORDER}"
        )
        assert not isinstance(refused.value, NotActiveError)
        assert life.state is start  # a refused step changes nothing


def test_the_table_covers_every_state_and_close_is_always_allowed() -> None:
    assert set(TRANSITIONS) == set(S)
    assert all(S.CLOSED in targets for targets in TRANSITIONS.values())
    assert ORDER == "open, configure, activate, deactivate, close"


def test_a_new_machine_is_closed() -> None:
    assert LifecycleMachine("the arm").state is S.CLOSED


@pytest.mark.parametrize("state", list(S))
def test_require_open_refuses_only_a_closed_device(state: LifecycleState) -> None:
    life = machine_in(state)
    if state is S.CLOSED:
        with pytest.raises(
            LifecycleError, match=r"^gripper 9 is closed: call open\(\) before stop"
        ):
            life.require_open("stop()")
    else:
        life.require_open("stop()")


@pytest.mark.parametrize("state", list(S))
def test_require_active_raises_not_active_with_the_state(state: LifecycleState) -> None:
    life = machine_in(state)
    if state is S.ACTIVE:
        life.require_active("moving it")
        return
    with pytest.raises(NotActiveError) as refused:
        life.require_active("moving it")
    assert str(refused.value) == f"gripper 9 is {state.value}: call activate() before moving it"


@pytest.mark.parametrize("state", list(S))
def test_require_names_the_states_wanted(state: LifecycleState) -> None:
    life = machine_in(state)
    wanted = (S.CONFIGURED, S.ACTIVE)
    if state in wanted:
        life.require(*wanted, action="update()")
        return
    with pytest.raises(LifecycleError) as refused:
        life.require(*wanted, action="update()")
    if state is S.CLOSED:  # the closed wording, the same as require_open's
        assert str(refused.value) == "gripper 9 is closed: call open() before update()"
    else:
        assert str(refused.value) == "gripper 9 is open: update() needs it configured or active"
    assert not isinstance(refused.value, NotActiveError)
