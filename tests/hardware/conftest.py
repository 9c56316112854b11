"""What every hardware test reads from the command line (options defined in tests/conftest.py)."""

from __future__ import annotations

import pytest


@pytest.fixture
def port(request: pytest.FixtureRequest) -> str:
    value: str = request.config.getoption("--port")
    return value


@pytest.fixture
def can_interface(request: pytest.FixtureRequest) -> str:
    value: str = request.config.getoption("--can-interface")
    return value
