"""Every fenced ``python`` and ``sh`` snippet in README.md works as written (issue 10, "The README
as written"); ``text`` fences are usage synopses (``[--option]``), not commands, and are not run.

Substitutions, so that the snippets run without hardware:

- ``/dev/ttyUSB0`` -> the link of ``graspio emulate robotiq --object-mm 40 --slave-id 9
  --slave-id 10 --timing fast`` (the grippers the snippets name);
- ``/dev/ttyACM0`` -> the link of ``graspio emulate barrett --timing fast`` in a snippet that
  opens slcan, else of ``graspio emulate proximity --surface-mm 10``;
- ``/dev/ttyACM1`` -> the link of ``graspio emulate usb-iss --target-mm 50``;
- ``can.Bus(interface="socketcan", channel="can0")`` -> python-can's slcan on the link of
  ``graspio emulate barrett --timing fast`` at 1 Mbit/s;
- in ``sh`` snippets, ``graspio`` -> ``python -m graspio.tools`` and a ``/tmp/NAME`` link ->
  a link in the test's own folder. A ``graspio emulate`` line is run as the daemon it is: its
  first line must be the port (or the link), and SIGTERM must end it with 0. Lines that make a
  venv and install into it are checked for their shape (a venv, then its own pip), not run.
"""

from __future__ import annotations

import re
import shlex
import signal
import subprocess
import sys
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

README = Path(__file__).resolve().parents[1] / "README.md"
FENCE = re.compile(r"^```(\w+)\n(.*?)^```", re.MULTILINE | re.DOTALL)
GRASPIO = [sys.executable, "-m", "graspio.tools"]
SOCKETCAN = 'can.Bus(interface="socketcan", channel="can0")'


def snippets(kind: str) -> list[str]:
    return [body for lang, body in FENCE.findall(README.read_text("utf-8")) if lang == kind]


@contextmanager
def daemon(args: list[str], link: Path) -> Iterator[str]:
    process = subprocess.Popen(
        [*GRASPIO, "emulate", *args, "--link", str(link)],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert process.stdout is not None
        first = process.stdout.readline().strip()
        assert first == str(link), process.communicate(timeout=30)
        yield first
    finally:
        process.send_signal(signal.SIGTERM)
        try:
            _out, err = process.communicate(timeout=30)
        finally:
            if process.poll() is None:
                process.kill()
                process.communicate()
        assert process.returncode == 0, err


def _emulated(code: str, folder: Path, stack: ExitStack) -> str:
    """``code`` with every hardware address replaced by a running emulator's (module doc)."""
    barrett = ["barrett", "--timing", "fast"]
    if SOCKETCAN in code:
        port = stack.enter_context(daemon(barrett, folder / "can0"))
        code = code.replace(
            SOCKETCAN,
            f'can.Bus(interface="slcan", channel="{port}", bitrate=1_000_000, sleep_after_open=0)',
        )
    devices = {
        "/dev/ttyUSB0": [
            *("robotiq", "--object-mm", "40", "--slave-id", "9", "--slave-id", "10"),
            *("--timing", "fast"),
        ],
        "/dev/ttyACM0": barrett if "slcan" in code else ["proximity", "--surface-mm", "10"],
        "/dev/ttyACM1": ["usb-iss", "--target-mm", "50"],
    }
    for path, args in devices.items():
        if path in code:
            port = stack.enter_context(daemon(args, folder / Path(path).name))
            code = code.replace(path, port)
    return code


PYTHON = snippets("python")


def test_the_readme_has_snippets() -> None:
    assert len(PYTHON) >= 6
    assert len(snippets("sh")) >= 3


@pytest.mark.parametrize("code", PYTHON, ids=[f"python-{i}" for i in range(len(PYTHON))])
def test_python_snippet_runs(code: str, tmp_path: Path) -> None:
    with ExitStack() as stack:
        runnable = _emulated(code, tmp_path, stack)
        assert "/dev/tty" not in runnable and "socketcan" not in runnable
        done = subprocess.run(
            [sys.executable, "-c", runnable],
            check=False,
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=300,
            stdin=subprocess.DEVNULL,
        )
    assert done.returncode == 0, f"{code}\n---\n{done.stderr}"
    assert "Traceback" not in done.stderr


SH_LINES = [line for body in snippets("sh") for line in body.splitlines() if line.strip()]


@pytest.mark.parametrize("line", SH_LINES)
def test_sh_snippet_works(line: str, tmp_path: Path) -> None:
    words = shlex.split(line.split("#", maxsplit=1)[0])
    if words[:3] == ["python3", "-m", "venv"]:
        venv = words[3]
        steps = [shlex.split(step) for step in line.split("&&")]
        assert steps[0] == ["python3", "-m", "venv", venv]
        assert steps[1][:2] == [f"{venv}/bin/pip", "install"], "install into the new venv"
        assert all(step[0].startswith(f"{venv}/bin/") for step in steps[1:])
        return
    assert words[:2] == ["graspio", "emulate"], f"no rule to check {line!r}"
    assert not any(w.startswith("[") for w in words), "a synopsis belongs in a text fence"
    link = words.index("--link") if "--link" in words else None
    args = words[2:]
    target = tmp_path / "port"
    if link is not None:
        target = tmp_path / Path(words[link + 1]).name
        args = words[2:link] + words[link + 2 :]
    with daemon(args, target) as port:
        assert Path(port).exists()
