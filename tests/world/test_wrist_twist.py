"""The world's wrist holds a twist until its deadline in world time, and the physics step that
crosses the deadline ends it there: a host that stops renewing a twist leaves the wrist moving
for at most one step past it."""

from __future__ import annotations

import pytest
from graspio.emulators.clock import SimulatedClock
from graspio.emulators.world.build import build_world
from graspio.emulators.world.scene import parse_scene

SCENE = parse_scene(
    {
        "name": "wrist",
        "table": {},
        "hand": {"model": "2f-85", "position_mm": [0, 0, 300], "rpy_deg": [180, 0, 0]},
    }
)


@pytest.mark.parametrize("hold_s", [0.1, 0.1037, 0.25])
def test_a_twist_stops_within_one_physics_step_of_its_deadline(hold_s: float) -> None:
    with build_world(SCENE) as built:
        world, wrist = built.world, built.hand.wrist  # type: ignore[union-attr]
        x0 = wrist.target[0][0]
        deadline = world.t_s + hold_s
        assert wrist.move_twist((0.05, 0.0, 0.0), (0.0, 0.0, 0.0), deadline_s=deadline) == (
            pytest.approx(hold_s)
        )
        while wrist.moving:
            world.step()
            assert world.t_s < deadline + world.dt_s + 1e-9
        assert deadline - 1e-9 <= world.t_s < deadline + world.dt_s + 1e-9
        # The target stopped where the twist had taken it at the deadline, and stays there.
        assert wrist.target[0][0] - x0 == pytest.approx(0.05 * hold_s, abs=1e-9)
        for _ in range(60):
            world.step()
        assert wrist.target[0][0] - x0 == pytest.approx(0.05 * hold_s, abs=1e-9)
        lin, _ = wrist.tool_velocity()
        assert abs(lin[0]) < 1e-3  # the hand came to rest behind it


def test_a_lock_step_clock_sees_the_twist_lapse_and_a_renewal_replace_it() -> None:
    with build_world(SCENE) as built:
        world, wrist = built.world, built.hand.wrist  # type: ignore[union-attr]
        clock = SimulatedClock(world.t_s)
        world.attach(clock)
        x0 = wrist.target[0][0]
        wrist.move_twist((0.02, 0.0, 0.0), (0.0, 0.0, 0.0), deadline_s=clock.now() + 0.2)
        clock.sleep(0.1)
        # Renewed half way: the new twist runs from where the first had got to.
        wrist.move_twist((-0.02, 0.0, 0.0), (0.0, 0.0, 0.0), deadline_s=clock.now() + 0.05)
        clock.sleep(1.0)
        assert not wrist.moving
        assert wrist.target[0][0] - x0 == pytest.approx(0.02 * 0.1 - 0.02 * 0.05, abs=1e-4)
        assert wrist.finishes_at_s() == pytest.approx(world.t_s)


def test_a_twist_needs_a_finite_deadline_and_one_already_past_holds_still() -> None:
    with build_world(SCENE) as built:
        world, wrist = built.world, built.hand.wrist  # type: ignore[union-attr]
        with pytest.raises(ValueError, match="deadline"):
            wrist.move_twist((0.01, 0.0, 0.0), (0.0, 0.0, 0.0), deadline_s=float("nan"))
        start = wrist.target[0]
        assert wrist.move_twist((0.01, 0.0, 0.0), (0, 0, 0), deadline_s=world.t_s - 1.0) == 0.0
        world.step()
        assert not wrist.moving
        assert wrist.target[0] == pytest.approx(start, abs=1e-12)
