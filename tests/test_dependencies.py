"""The import rules of ARCHITECTURE.md §1, enforced on the source."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PROJECT = ("app", "fsm", "adapters", "models")
HEAVY = (
    "pybullet",
    "pybullet_data",
    "qi",
    "pocketsphinx",
    "matplotlib",
    "PIL",
    "sounddevice",
    "cv2",
    "mediapipe",
    "skimage",
)


def sources(package: str) -> list[Path]:
    return sorted(p for p in (ROOT / package).rglob("*.py"))


def imports(path: Path) -> list[tuple[str, bool]]:
    """(module, at_module_level) for every import in ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    out: list[tuple[str, bool]] = []
    top_level = {id(n) for n in tree.body}
    type_checking: set[int] = set()
    for stmt in tree.body:
        if isinstance(stmt, ast.If) and "TYPE_CHECKING" in ast.unparse(stmt.test):
            type_checking |= {id(n) for n in ast.walk(stmt)}

    for node in ast.walk(tree):
        if id(node) in type_checking:
            continue
        if isinstance(node, ast.Import):
            for alias in node.names:
                out.append((alias.name, id(node) in top_level))
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append((node.module, id(node) in top_level))
    return out


def project_root(module: str) -> str | None:
    head = module.split(".", maxsplit=1)[0]
    return head if head in PROJECT else None


def rel(path: Path) -> str:
    return str(path.relative_to(ROOT))


def test_models_import_nothing_of_the_project_but_models() -> None:
    bad = [
        (rel(p), m)
        for p in sources("models")
        for m, _ in imports(p)
        if project_root(m) not in (None, "models")
    ]
    assert bad == []


def test_the_wire_contract_imports_nothing_of_the_project() -> None:
    path = ROOT / "adapters" / "messages.py"
    assert [m for m, _ in imports(path) if project_root(m)] == []


def test_adapters_import_only_models_and_adapters() -> None:
    bad = [
        (rel(p), m)
        for p in sources("adapters")
        for m, _ in imports(p)
        if project_root(m) in ("app", "fsm")
    ]
    assert bad == []


def test_fsm_imports_only_models_and_the_contract() -> None:
    bad = []
    for p in sources("fsm"):
        for m, _ in imports(p):
            root = project_root(m)
            if (
                (root == "adapters" and m != "adapters.messages")
                or root == "app"
                or m.split(".")[0] in ("zenoh", *HEAVY)
            ):
                bad.append((rel(p), m))
    assert bad == []


def test_zenoh_lives_in_app_only() -> None:
    bad = [
        (rel(p), m)
        for pkg in ("models", "fsm", "adapters")
        for p in sources(pkg)
        for m, _ in imports(p)
        if m.split(".")[0] == "zenoh"
    ]
    assert bad == []


@pytest.mark.parametrize("package", PROJECT)
def test_heavy_sdks_are_imported_lazily(package: str) -> None:
    bad = [
        (rel(p), m)
        for p in sources(package)
        for m, top in imports(p)
        if top and m.split(".")[0] in HEAVY
    ]
    assert bad == []


def test_the_rules_see_real_imports() -> None:
    """The checker itself finds imports (so the tests above cannot pass vacuously)."""
    found = {m for p in sources("fsm") for m, _ in imports(p)}
    assert "adapters.messages" in found and "models.retarget" in found
    lazy = [m for p in sources("adapters") for m, top in imports(p) if not top]
    assert any(m.split(".")[0] in HEAVY for m in lazy) or any(
        "import_optional" in p.read_text() for p in sources("adapters")
    )
