"""The import graph of every pegvib_opt module, read from the source (``ast``; imports
inside functions and ``if`` blocks count too, since they run when called): no circle
between modules, none between the subpackages ("rooms"), and each room imports only the
rooms docs/architecture.md allows it."""

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "pegvib_opt"

SCIENCE = {"impact", "search", "engagement", "paths", "strategies", "codesign"}
# what each room may import (besides the shared top-level modules: errors, units,
# _validate, geometry, claims, _figures, _tables, config and the package itself)
RUNS_FOR_SCIENCE = {"runs", "runs._io", "runs.identity", "runs.parallel", "runs.optuna_storage",
                    "runs.log"}
ALLOWED = {
    "paths": set(),
    "search": {"paths"} | RUNS_FOR_SCIENCE,
    "impact": RUNS_FOR_SCIENCE,
    "engagement": {"paths", "search"} | RUNS_FOR_SCIENCE,
    "strategies": {"paths", "search", "engagement"} | RUNS_FOR_SCIENCE,
    "codesign": {"impact", "search", "paths", "engagement"} | RUNS_FOR_SCIENCE,
    "runs": set(),
    "schemas": SCIENCE,
    "workflows": SCIENCE | {"runs", "schemas"},
    "cli": SCIENCE | {"runs", "schemas", "workflows"},
}
TOP_SHARED = {"errors", "units", "_validate", "geometry", "claims", "_figures", "_tables",
              "config", "_args", "_compat", "_jit", ""}


def module_name(path: Path) -> str:
    parts = ["pegvib_opt", *path.relative_to(PKG).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PKG.rglob("*.py"))}


MODULES = _modules()


def _resolve(importer: str, is_pkg: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = importer.split(".") if is_pkg else importer.split(".")[:-1]
    base = base[: len(base) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def _ancestors(mod: str) -> list[str]:
    parts = mod.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def imports_of(mod: str) -> set[str]:
    """The pegvib_opt modules that importing (or calling into) ``mod`` imports: each
    target, and the packages above it that are not above ``mod`` (their __init__ runs)."""
    path = MODULES[mod]
    is_pkg = path.name == "__init__.py"
    tree = ast.parse(path.read_text(), filename=str(path))
    out: set[str] = set()
    for node in ast.walk(tree):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(mod, is_pkg, node)
            targets = [base]
            targets += [f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in MODULES]
        for t in targets:
            if t.split(".")[0] != "pegvib_opt":
                continue
            while t not in MODULES:  # ``import pegvib_opt.x.y`` of a name that is not a module
                t = t.rpartition(".")[0]
            mine = set(_ancestors(mod)) | {mod}
            out |= {a for a in [*_ancestors(t), t] if a not in mine}
    return out


GRAPH = {m: imports_of(m) for m in MODULES}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one node (Tarjan), each as a list."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def room(mod: str) -> str:
    parts = mod.split(".")
    return parts[1] if len(parts) > 1 and (PKG / parts[1]).is_dir() else ""


def test_the_graph_sees_function_level_and_relative_imports():
    # the reader itself: codesign.solve imports .polish inside a function, and
    # runs.report imports runs.provenance relatively inside one
    assert "pegvib_opt.codesign.polish" in GRAPH["pegvib_opt.codesign.solve"]
    assert "pegvib_opt.runs.provenance" in GRAPH["pegvib_opt.runs.report"]
    assert "pegvib_opt.strategies" in GRAPH["pegvib_opt.workflows.strategies"]  # the package's __init__ runs
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_circle_between_modules():
    assert _cycles(GRAPH) == []


def test_no_import_circle_between_rooms():
    rooms: dict[str, set[str]] = {}
    for m, deps in GRAPH.items():
        a = room(m)
        if a:
            rooms.setdefault(a, set()).update(room(d) for d in deps if room(d) not in ("", a))
    assert _cycles(rooms) == []


@pytest.mark.parametrize("mod", sorted(MODULES))
def test_each_room_imports_only_what_it_may(mod):
    mine = room(mod)
    bad = []
    for dep in sorted(GRAPH[mod]):
        theirs = room(dep)
        if theirs == mine:
            continue
        if theirs == "":
            name = dep.removeprefix("pegvib_opt").lstrip(".")
            if name not in TOP_SHARED and not (mine == "" and name):
                bad.append(dep)
            continue
        if mine == "":  # top-level shared modules import no room except runs (recording)
            if theirs != "runs":
                bad.append(dep)
            continue
        allowed = ALLOWED[mine]
        short = dep.removeprefix("pegvib_opt.")
        if theirs not in allowed and short not in allowed:
            bad.append(dep)
    assert bad == [], f"{mod} imports {bad}"
