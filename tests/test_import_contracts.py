"""ARCHITECTURE.md's "never imports" table, enforced.

The contracts live in pyproject's [tool.importlinter] and are checked by import-linter
(`lint-imports`), which builds the import graph, follows indirect imports and, with
``include_external_packages``, sees pyserial, python-can and pybullet. graspio is a namespace
package, so each portion (graspio.protocols, graspio.drivers, ...) is a root package.

Here:
- `lint-imports` runs on the working tree;
- every contract is shown to bite: a small fake graspio tree, clean and then with one violating
  import at a time, must break exactly the contracts that import breaks;
- protocols' "no I/O, threads or clock" is checked again by an AST scan, which does not depend on
  import-linter listing the standard library (grimp does today, but that is not documented), and
  that scan is shown to bite as well.
"""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("protocols", "drivers", "emulators", "control", "tools")
LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")
CONFIG = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"][
    "importlinter"
]
CONTRACT_NAMES = {c["id"]: c["name"] for c in CONFIG["contracts"]}


def _lint_imports(cwd: Path, pythonpath: Path) -> tuple[subprocess.CompletedProcess[str], set[str]]:
    """Run lint-imports; return the result and the ids of the broken contracts."""
    env = {
        **{k: v for k, v in os.environ.items() if not k.startswith("PYTHON")},
        "PYTHONPATH": str(pythonpath),
        "COLUMNS": "1000",  # one contract per line, unwrapped
        "NO_COLOR": "1",
    }
    result = subprocess.run(
        [str(LINT_IMPORTS), "--no-cache", "--no-logo"],  # reads cwd/pyproject.toml
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        stdin=subprocess.DEVNULL,
        timeout=300,
        check=False,
    )
    lines = result.stdout.splitlines()

    def reported(name: str, verdict: str) -> bool:  # "<name> KEPT (4 ignored imports)"
        return any(line.startswith(f"{name} {verdict}") for line in lines)

    broken = {cid for cid, name in CONTRACT_NAMES.items() if reported(name, "BROKEN")}
    kept = {cid for cid, name in CONTRACT_NAMES.items() if reported(name, "KEPT")}
    assert broken | kept == set(CONTRACT_NAMES), (
        f"unreadable report:\n{result.stdout}\n{result.stderr}"
    )
    return result, broken


def _graspio_view(tmp: Path, source_root: Path) -> Path:
    """A directory where graspio/<folder> links to <source_root>/<folder>.

    The editable install is a link tree made at install time, so a module added since would be
    invisible to lint-imports through it; this view always shows the working tree.
    """
    view = tmp / "view"
    (view / "graspio").mkdir(parents=True)
    for folder in FOLDERS:
        (view / "graspio" / folder).symlink_to(source_root / folder, target_is_directory=True)
    return view


def test_contracts_cover_the_table() -> None:
    assert CONFIG["root_packages"] == [f"graspio.{folder}" for folder in FOLDERS]
    assert CONFIG["include_external_packages"] is True
    assert set(CONTRACT_NAMES) == {
        "protocols",
        "drivers",
        "emulators",
        "control-io",
        "control-interfaces",
        "pybullet-in-world",
        "tools-on-top",
        "no-bare-folders",
    }


def test_working_tree_keeps_every_contract(tmp_path: Path) -> None:
    result, broken = _lint_imports(ROOT, _graspio_view(tmp_path, ROOT))
    assert result.returncode == 0 and not broken, result.stdout + result.stderr


# --- the contracts bite --------------------------------------------------------------------------

# A fake graspio that keeps every contract, shaped like the real one: drivers on pyserial, the
# world on pybullet, hosts that serve the world, control on interfaces and errors, tools on top.
_CLEAN_TREE = {
    "protocols/__init__.py": "",
    "protocols/errors.py": "class GraspioError(Exception):\n    pass\n",
    "protocols/crc.py": "import struct\nfrom graspio.protocols.errors import GraspioError\n",
    "drivers/__init__.py": "",
    "drivers/errors.py": "from graspio.protocols.errors import GraspioError\n",
    "drivers/interfaces.py": "import numpy\nfrom typing import Protocol\n",
    "drivers/robotiq.py": (
        "import threading\nimport serial\nfrom graspio.protocols import crc\n"
        "from graspio.drivers import errors, interfaces\n"
    ),
    "emulators/__init__.py": "",
    "emulators/firmware/__init__.py": "from graspio.protocols import crc\n",
    "emulators/hosts/__init__.py": (
        "import serial\nfrom graspio.emulators import world\n"
        "from graspio.emulators.firmware import *\n"
    ),
    "emulators/world/__init__.py": "import pybullet\nimport pybullet_data\n",
    "emulators/world/scene.py": "import pybullet as p\nfrom pybullet_utils import bullet_client\n",
    "control/__init__.py": (
        "from graspio.drivers.interfaces import Protocol\n"
        "from graspio.drivers.errors import GraspioError\n"
    ),
    "control/estimators/__init__.py": "",
    "control/estimators/slip.py": (
        "import scipy\nimport graspio.drivers.interfaces\nfrom graspio.drivers import errors\n"
    ),
    "tools/__init__.py": "",
    "tools/cli.py": (
        "from graspio.drivers.robotiq import errors\nfrom graspio.emulators.world import scene\n"
        "from graspio.emulators import hosts\nfrom graspio.control.estimators import slip\n"
    ),
}

# Each: the file, its one import, and exactly the contracts that import must break.
_VIOLATIONS = [
    pytest.param(
        "protocols/bad.py",
        "from graspio.drivers import errors",
        {"protocols"},
        id="protocols imports a driver",
    ),
    pytest.param(
        "protocols/bad.py",
        "import serial.tools.list_ports",
        {"protocols"},
        id="protocols imports pyserial",
    ),
    pytest.param(
        "protocols/bad.py",
        "from can import Message",
        {"protocols"},
        id="protocols imports python-can",
    ),
    pytest.param("protocols/bad.py", "import time", {"protocols"}, id="protocols reads the clock"),
    pytest.param(
        "protocols/bad.py",
        "from threading import Thread",
        {"protocols"},
        id="protocols starts a thread",
    ),
    pytest.param(
        "protocols/bad.py",
        "import graspio.tools",
        {"protocols", "tools-on-top"},
        id="protocols imports tools",
    ),
    pytest.param(
        "drivers/bad.py",
        "from graspio.emulators import firmware",
        {"drivers"},
        id="drivers imports an emulator",
    ),
    pytest.param(
        "drivers/bad.py",
        "import pybullet",
        {"drivers", "pybullet-in-world"},
        id="drivers imports pybullet",
    ),
    pytest.param(
        "drivers/bad.py",
        "from graspio.emulators.world import scene",
        {"drivers"},
        id="drivers reaches pybullet via the world",
    ),
    pytest.param(
        "drivers/bad.py", "import graspio.control", {"drivers"}, id="drivers imports control"
    ),
    pytest.param(
        "emulators/hosts/bad.py",
        "from graspio.drivers.errors import GraspioError",
        {"emulators"},
        id="emulators imports a driver",
    ),
    pytest.param(
        "emulators/bad.py",
        "import graspio.tools.cli",
        {"emulators", "tools-on-top"},
        id="emulators imports tools",
    ),
    pytest.param(
        "emulators/hosts/bad.py",
        "import pybullet",
        {"pybullet-in-world"},
        id="an emulator host imports pybullet",
    ),
    pytest.param(
        "emulators/worldly.py",
        "import pybullet_data",
        {"pybullet-in-world"},
        id="a sibling of world imports pybullet",
    ),
    pytest.param(
        "tools/bad.py", "import pybullet", {"pybullet-in-world"}, id="tools imports pybullet itself"
    ),
    pytest.param(
        "control/bad.py",
        "from graspio.drivers.robotiq import errors",
        {"control-interfaces", "control-io"},
        id="control imports a concrete driver",
    ),
    pytest.param(
        "control/estimators/bad.py",
        "import graspio.drivers",
        {"control-interfaces"},
        id="control imports the drivers package",
    ),
    pytest.param(
        "control/bad.py",
        "from graspio.protocols.crc import struct",
        {"control-interfaces"},
        id="control imports a codec",
    ),
    pytest.param("control/bad.py", "import serial", {"control-io"}, id="control imports pyserial"),
    pytest.param("control/bad.py", "import can", {"control-io"}, id="control imports python-can"),
    pytest.param(
        "control/bad.py",
        "from graspio.emulators import firmware",
        {"control-io"},
        id="control imports an emulator",
    ),
    pytest.param(
        "control/bad.py",
        "from graspio.tools import cli",
        {"control-io", "tools-on-top"},
        id="control imports tools",
    ),
    pytest.param(
        "drivers/interfaces.py",
        "import serial",
        {"control-io"},
        id="control reaches pyserial through an interface",
    ),
    pytest.param(
        "tools/bad.py", "import drivers.robotiq", {"no-bare-folders"}, id="a bare folder import"
    ),
    pytest.param(
        "control/bad.py", "from protocols import crc", {"no-bare-folders"}, id="a bare from-import"
    ),
]


def _fake_tree(tmp: Path, extra: dict[str, str]) -> Path:
    tree = tmp / "site"
    for rel, text in {**_CLEAN_TREE, **extra}.items():
        path = tree / "graspio" / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text + ("\n" if text and not text.endswith("\n") else ""), encoding="utf-8")
    # The repository's own contracts, unchanged.
    (tmp / "pyproject.toml").write_text((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    return tree


@pytest.mark.slow
def test_fake_clean_tree_keeps_every_contract(tmp_path: Path) -> None:
    """The world may import pybullet, hosts and tools may import the world, control may use
    interfaces and errors (which reach protocols): none of that is a violation."""
    tree = _fake_tree(tmp_path, {})
    result, broken = _lint_imports(tmp_path, tree)
    assert result.returncode == 0 and not broken, result.stdout + result.stderr


@pytest.mark.slow
@pytest.mark.parametrize(("path", "source", "expected"), _VIOLATIONS)
def test_each_violation_breaks_its_contract(
    tmp_path: Path, path: str, source: str, expected: set[str]
) -> None:
    tree = _fake_tree(tmp_path, {path: source})
    result, broken = _lint_imports(tmp_path, tree)
    assert result.returncode != 0, result.stdout
    assert broken == expected, result.stdout


@pytest.mark.slow
def test_control_reading_world_truth_breaks_a_contract(tmp_path: Path) -> None:
    """graspio.emulators.world.truth is for tools, which judge on it; a controller that imports
    it breaks control-io. Shown on a copy of the real tree, so the real module is the one seen."""
    source = tmp_path / "src"
    for folder in FOLDERS:
        shutil.copytree(
            ROOT / folder, source / folder, ignore=shutil.ignore_patterns("__pycache__")
        )
    (source / "control" / "_reads_truth.py").write_text(
        "from graspio.emulators.world.truth import surface_pose\n", encoding="utf-8"
    )
    (tmp_path / "pyproject.toml").write_text((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    result, broken = _lint_imports(tmp_path, _graspio_view(tmp_path, source))
    assert result.returncode != 0 and "control-io" in broken, result.stdout
    assert "graspio.control._reads_truth -> graspio.emulators.world.truth" in result.stdout


# --- protocols: no I/O, threads or clock, by AST ------------------------------------------------

# Anything may use the standard library, numpy and scipy (ARCHITECTURE.md), except that
# protocols does no I/O, starts no thread and reads no clock.
PROTOCOLS_BANNED = frozenset(
    {
        "time", "datetime", "sched", "signal",
        "threading", "_thread", "multiprocessing", "concurrent", "asyncio", "queue",
        "socket", "socketserver", "ssl", "select", "selectors", "subprocess",
        "os", "pty", "tty", "termios", "fcntl", "mmap",
        "serial", "can", "pybullet", "pybullet_data", "pybullet_utils",
    }
)  # fmt: skip
PROTOCOLS_ALLOWED_THIRD_PARTY = frozenset({"numpy", "scipy"})
_DYNAMIC_IMPORTERS = {"__import__", "import_module"}


def imported_modules(source: str) -> list[tuple[int, str]]:
    """(line, absolute module name) for every import in ``source``, at any depth, including
    ``__import__("x")`` and ``importlib.import_module("x")`` with a literal name. Relative
    imports come out as ``.name`` (ruff bans them in this repository)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            found.append((node.lineno, "." * node.level + (node.module or "")))
        elif isinstance(node, ast.Call):
            func = node.func
            name = func.id if isinstance(func, ast.Name) else getattr(func, "attr", None)
            if name in _DYNAMIC_IMPORTERS and node.args:
                arg = node.args[0]
                if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                    found.append((node.lineno, arg.value))
                else:
                    found.append((node.lineno, "<dynamic import>"))
    return sorted(found)


def protocols_violations(source: str) -> list[tuple[int, str]]:
    """Imports that protocols may not make: the banned modules, other graspio layers, relative
    or dynamic imports, and third-party packages other than numpy and scipy."""
    bad = []
    for line, module in imported_modules(source):
        top = module.split(".")[0]
        if top == "graspio":
            ok = module == "graspio.protocols" or module.startswith("graspio.protocols.")
        elif top in PROTOCOLS_BANNED or not top:
            ok = False
        else:
            ok = top in sys.stdlib_module_names or top in PROTOCOLS_ALLOWED_THIRD_PARTY
        if not ok:
            bad.append((line, module))
    return bad


def test_protocols_import_no_io_thread_or_clock() -> None:
    files = sorted((ROOT / "protocols").rglob("*.py"))
    assert files
    report = [
        f"{path.relative_to(ROOT)}:{line}: {module}"
        for path in files
        for line, module in protocols_violations(path.read_text(encoding="utf-8"))
    ]
    assert report == []


def test_protocols_ast_check_bites() -> None:
    source = textwrap.dedent(
        """
        import struct
        from dataclasses import dataclass
        from enum import IntEnum
        import numpy as np
        from graspio.protocols.crc import crc16_modbus
        import graspio.protocols.errors
        import time
        from threading import Lock
        import os.path
        import socket as s
        from . import sibling
        from graspio.drivers.errors import TransportError
        import serial
        import requests

        def later():
            import asyncio
            from time import monotonic
            __import__("selectors")
            importlib.import_module("subprocess")
            importlib.import_module(name)

        if TYPE_CHECKING:
            from concurrent.futures import Future
        """
    )
    assert protocols_violations(source) == [
        (8, "time"),
        (9, "threading"),
        (10, "os.path"),
        (11, "socket"),
        (12, "."),
        (13, "graspio.drivers.errors"),
        (14, "serial"),
        (15, "requests"),
        (18, "asyncio"),
        (19, "time"),
        (20, "selectors"),
        (21, "subprocess"),
        (22, "<dynamic import>"),
        (25, "concurrent.futures"),
    ]
