"""The import direction of the code base, read from the source (imports inside functions count).

Layers: ``tensorsyn`` (the library) <- ``tasks`` (dm-control composer tasks, the TorchRL adapter)
<- ``launchers``. The library never imports ``tasks``; library code that needs an environment
receives one built by Hydra. Inside ``tensorsyn`` the subpackages (and top-level modules, each its
own node) form a directed acyclic graph.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# Edges (importer node, imported node) known to be wrong and owned by another change; each must
# disappear when its fix lands (the test fails if a listed edge no longer exists, so the list shrinks).
KNOWN_VIOLATIONS: set[tuple[str, str]] = set()


def _module(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, module: str | None = None) -> set[str]:
    """Every absolute module name imported anywhere in the file; relative imports resolved."""
    module, out = module or _module(path), set()
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            out.add(base)
            out |= {f"{base}.{a.name}" for a in node.names}  # `from pkg import submodule`
    return out


def _node(module: str) -> str:
    """``tensorsyn.data.verify`` -> ``tensorsyn.data``; a top-level module is its own node."""
    return ".".join(module.split(".")[:2])


def _library_graph() -> dict[tuple[str, str], list[str]]:
    """{(importer node, imported node): the imports that make the edge} over tensorsyn's files."""
    edges: dict[tuple[str, str], list[str]] = {}
    known = {_module(p) for p in (ROOT / "tensorsyn").rglob("*.py")}
    for path in sorted((ROOT / "tensorsyn").rglob("*.py")):
        src = _node(_module(path))
        for name in sorted(_imports(path)):
            top = name.split(".")[0]
            if top == "tasks" or (top == "tensorsyn" and name in known and name != "tensorsyn"):
                dst = _node(name)
                if dst != src:
                    edges.setdefault((src, dst), []).append(f"{path.relative_to(ROOT)} imports {name}")
    return edges


def _cycles(edges) -> list[list[str]]:
    """The strongly connected components with more than one node (Tarjan)."""
    succ: dict[str, list[str]] = {}
    for a, b in edges:
        succ.setdefault(a, []).append(b)
        succ.setdefault(b, [])
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in succ[v]:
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
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(succ):
        if v not in index:
            visit(v)
    return out


def test_library_never_imports_tasks():
    edges = _library_graph()
    bad = [w for e, ws in edges.items() if e[1].split(".")[0] == "tasks" and e not in KNOWN_VIOLATIONS for w in ws]
    assert not bad, "tensorsyn must not import tasks:\n" + "\n".join(bad)


def test_no_import_cycles_between_library_subpackages():
    edges = {e: w for e, w in _library_graph().items() if e not in KNOWN_VIOLATIONS}
    cycles = _cycles(edges)
    lines = [f"{' <-> '.join(c)}:\n    " + "\n    ".join(w for e, ws in edges.items() if set(e) <= set(c) for w in ws)
             for c in cycles]
    assert not cycles, "import cycles between tensorsyn subpackages:\n" + "\n".join(lines)


def test_known_violations_still_exist():
    """A fixed violation must leave KNOWN_VIOLATIONS, so the exemption list only shrinks."""
    edges = _library_graph()
    assert not [e for e in KNOWN_VIOLATIONS if e not in edges]


def test_the_checker_sees_imports_inside_functions_and_cycles(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("def f():\n    from tasks.scene import build\n    import tensorsyn.sim.scene\n    from . import x\n")
    assert {"tasks.scene", "tensorsyn.sim.scene", "tensorsyn.data.x"} <= _imports(f, "tensorsyn.data.m")
    assert _cycles({("a", "b"): [], ("b", "c"): [], ("c", "a"): [], ("c", "d"): []}) == [["a", "b", "c"]]
    assert _cycles({("a", "b"): [], ("b", "c"): []}) == []
