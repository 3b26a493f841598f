"""Without ``qi`` (NAOqi's SDK: wheels only for Linux x86_64, CPython 3.11-3.12) every
module of the package imports, the default configuration validates, and the naoqi
adapter says what is missing. ``qi`` is hidden from a child interpreter by an import
blocker; nothing is uninstalled."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

CHILD = textwrap.dedent(
    """
    import importlib, importlib.abc, pkgutil, sys

    class NoQi(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path=None, target=None):
            if name == "qi" or name.startswith("qi."):
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
            return None

    sys.meta_path.insert(0, NoQi())
    imported = 0
    for package in ("app", "fsm", "adapters", "models"):
        importlib.import_module(package)
        for info in pkgutil.walk_packages(sys.modules[package].__path__, package + "."):
            importlib.import_module(info.name)
            imported += 1

    from app.config import load_config
    from adapters.base import MissingDependency
    from adapters.robot.naoqi import NaoqiBackend, NaoqiSettings

    cfg = load_config()
    try:
        NaoqiBackend(NaoqiSettings()).setup()
    except MissingDependency as err:
        print("MESSAGE", err)
    assert "qi" not in sys.modules
    print("IMPORTED", imported, "ROBOT", cfg.robot.adapter)
    """
)


def test_package_imports_and_default_config_validates_without_qi() -> None:
    proc = subprocess.run(
        [sys.executable, "-c", CHILD],
        check=False, cwd=REPO, capture_output=True, text=True, timeout=240,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    lines = dict(line.split(" ", 1) for line in proc.stdout.splitlines() if " " in line)
    imported = int(lines["IMPORTED"].split()[0])
    assert imported > 50  # every module of the four packages, not a handful
    message = lines["MESSAGE"]
    assert "qi is not installed" in message
    assert "pip install 'naomi[naoqi]'" in message
    assert "Linux x86_64 with CPython 3.11-3.12" in message
