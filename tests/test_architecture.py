"""The shape of the package: no import cycles, short functions, a documented public surface."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "pinuam"
OPTIONAL = {"pinuam.ocp", "pinuam.gym"}  # extras may import optional packages


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PKG.rglob("*.py"))}


def _is_type_checking(node: ast.If) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or (
        isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING"
    )


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """pinuam modules imported by ``name`` anywhere (functions included), except under
    ``if TYPE_CHECKING:`` (annotations only, never executed)."""
    tree = ast.parse(path.read_text())
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and _is_type_checking(node):
            skip.update(id(n) for b in node.body for n in ast.walk(b))
    is_pkg = path.name == "__init__.py"
    package = name if is_pkg else name.rpartition(".")[0]
    out: set[str] = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            targets = [mod] + [f"{mod}.{a.name}" for a in node.names]
        for t in targets:
            while t and t not in known:
                t = t.rpartition(".")[0]
            if t and t != name and t.startswith("pinuam"):
                out.add(t)
    return out


def _graph() -> dict[str, set[str]]:
    mods = _modules()
    known = set(mods)
    graph = {m: _imports(m, p, known) for m, p in mods.items()}
    # a package imports its __init__ chain implicitly: a submodule's parent package is not
    # an edge of the submodule (importing pinuam.sim.loop runs pinuam/sim/__init__ first,
    # but that is Python's doing, not a dependency of loop.py)
    return graph


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle among modules that are not packages' ``__init__`` re-export hubs."""
    hubs = {m for m, p in _modules().items() if p.name == "__init__.py"}
    g = {m: {t for t in ts if t not in hubs} for m, ts in graph.items() if m not in hubs}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m: str) -> list[str] | None:
        state[m] = 1
        stack.append(m)
        for t in sorted(g.get(m, ())):
            if state.get(t) == 1:
                return stack[stack.index(t) :] + [t]
            if t not in state:
                found = visit(t)
                if found:
                    return found
        stack.pop()
        state[m] = 2
        return None

    for m in sorted(g):
        if m not in state:
            found = visit(m)
            if found:
                return found
    return None


def test_no_import_cycle_between_modules():
    """Data flows one way: no module imports (even lazily) a module that imports it back."""
    cycle = _find_cycle(_graph())
    assert cycle is None, " -> ".join(cycle or [])


def test_the_cycle_finder_finds_a_cycle():
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _find_cycle({"a": {"b"}, "b": set()}) is None


def _functions():
    for name, path in _modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                yield name, node


def test_no_function_longer_than_80_lines():
    long = [
        f"{m}.{f.name} ({f.end_lineno - f.lineno + 1} lines)"
        for m, f in _functions()
        if f.end_lineno - f.lineno + 1 > 80
    ]
    assert not long, long


def test_simulate_is_a_short_orchestrator():
    (f,) = [f for m, f in _functions() if m == "pinuam.sim.loop" and f.name == "simulate"]
    body_start = f.body[1].lineno if isinstance(f.body[0], ast.Expr) else f.body[0].lineno
    assert f.end_lineno - f.lineno + 1 < 120  # signature and docstring included
    assert f.end_lineno - body_start + 1 < 60, "simulate's body must stay under 60 lines"


LIBRARY = sorted(
    m for m in _modules() if not m.startswith(("pinuam.commands", "pinuam.cli", "pinuam.__main__"))
)


@pytest.mark.parametrize("name", LIBRARY)
def test_every_library_module_declares_its_public_names(name):
    """Packages and library modules list what a user imports (the CLI is not a library)."""
    if any(name == o or name.startswith(o + ".") for o in OPTIONAL):
        pytest.skip("optional extra")
    mod = importlib.import_module(name)
    public = getattr(mod, "__all__", None)
    assert public is not None, f"{name} has no __all__"
    for item in public:
        assert hasattr(mod, item), f"{name}.__all__ lists {item!r}, which it does not define"


def test_the_controller_registry_is_read_only():
    from pinuam.control import CONTROLLERS

    with pytest.raises(TypeError):
        CONTROLLERS["mine"] = object  # type: ignore[index]
    assert set(CONTROLLERS) == {
        "pseudoinverse",
        "nullspace",
        "generalized-jacobian",
        "generalized-jacobian-nullspace",
    }
