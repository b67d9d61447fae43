"""The import graph of gpuemu and celproj, walked with ``ast`` (no module is imported).

Rules (docs/architecture.md):

* gpuemu never imports celproj (the "GL" does not know the application);
* celproj imports only public gpuemu names: no private gpuemu module (a path component that
  starts with ``_``, such as ``gpuemu._kernel_cache``) and no ``_name`` from a gpuemu module.
  Inside one package private imports are fine;
* no import cycles among the modules of either package.

Every import statement counts, at module level and inside functions alike (a function-level
import closes a cycle as soon as the function runs), except those under ``if TYPE_CHECKING:``
(never executed). ``from pkg import name`` is an edge to the submodule ``pkg.name`` when that
is a module, else to ``pkg``; importing a submodule also runs its package's ``__init__``, but
that implicit edge is not counted (a package re-exporting its submodules is not a cycle).
"""
from __future__ import annotations

import ast
import functools
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("gpuemu", "celproj")


def _modules() -> dict:
    """Module name -> (path, is_package) for every .py file of the packages."""
    out = {}
    for pkg in PACKAGES:
        for p in sorted((ROOT / pkg).rglob("*.py")):
            rel = p.relative_to(ROOT).with_suffix("")
            parts = list(rel.parts)
            is_pkg = parts[-1] == "__init__"
            if is_pkg:
                parts = parts[:-1]
            out[".".join(parts)] = (p, is_pkg)
    return out


MODULES = _modules()


def _type_checking_lines(tree) -> set:
    """Line numbers inside ``if TYPE_CHECKING:`` blocks."""
    lines = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If):
            t = node.test
            name = t.id if isinstance(t, ast.Name) else getattr(t, "attr", None)
            if name == "TYPE_CHECKING":
                for sub in node.body:
                    lines.update(range(sub.lineno, sub.end_lineno + 1))
    return lines


@functools.lru_cache(maxsize=None)
def imports_of(module: str) -> list:
    """``(target module, imported name or None, line)`` for every import of ``module``."""
    path, is_pkg = MODULES[module]
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    skip = _type_checking_lines(tree)
    here = module.split(".") if is_pkg else module.split(".")[:-1]
    out = []
    for node in ast.walk(tree):
        if getattr(node, "lineno", None) in skip:
            continue
        if isinstance(node, ast.Import):
            for a in node.names:
                out.append((a.name, None, node.lineno))
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here[:len(here) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            for a in node.names:
                sub = f"{target}.{a.name}"
                if sub in MODULES:
                    out.append((sub, None, node.lineno))
                else:
                    out.append((target, a.name, node.lineno))
    return out


@functools.lru_cache(maxsize=None)
def _graph() -> dict:
    graph = {}
    for m in MODULES:
        graph[m] = sorted({t for t, _, _ in imports_of(m) if t in MODULES and t != m})
    return graph


def _cycles(graph: dict) -> list:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        work = [(v, iter(graph[v]))]
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        while work:
            node, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(graph[w])))
                    break
                if w in on:
                    low[node] = min(low[node], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.append(w)
                        if w == node:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_walk_sees_the_packages():
    # a walk that found nothing would pass every rule below
    assert "gpuemu.context" in MODULES and "celproj.projection.renderer" in MODULES
    found = {(t, n) for t, n, _ in imports_of("celproj.projection.renderer")}
    assert ("gpuemu.gl", None) in found            # "from gpuemu import gl": the module
    assert ("celproj.projection.options", "validate_options") in found
    graph = _graph()
    assert "celproj.mesh.tetmesh" in graph["celproj.mesh.readers"]
    # a function-level import is an edge too
    assert "celproj.reference" in graph["celproj.projection.renderer"]


def test_gpuemu_never_imports_celproj():
    bad = [f"{m}:{line}: imports {t}" for m in MODULES if m.startswith("gpuemu")
           for t, _, line in imports_of(m) if t == "celproj" or t.startswith("celproj.")]
    assert not bad, "\n".join(bad)


def test_celproj_imports_no_private_gpuemu_name():
    bad = []
    for m in MODULES:
        if not m.startswith("celproj"):
            continue
        for t, name, line in imports_of(m):
            if t != "gpuemu" and not t.startswith("gpuemu."):
                continue
            if any(part.startswith("_") for part in t.split(".")):
                bad.append(f"{m}:{line}: imports the private module {t}")
            elif name is not None and name.startswith("_"):
                bad.append(f"{m}:{line}: imports the private name {t}.{name}")
    assert not bad, "\n".join(bad)


def test_no_import_cycles():
    cycles = _cycles(_graph())
    assert not cycles, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in cycles)


def test_the_cycle_finder_finds_cycles():
    assert _cycles({"a": ["b"], "b": ["c"], "c": ["a"], "d": ["a"]}) == [["a", "b", "c"]]
    assert _cycles({"a": ["b"], "b": []}) == []


def test_models_import_no_path():
    # a model says what its fragment stage is (ModelSetup.stage, data); the paths build it
    bad = [f"{m}:{line}: imports {t}" for m in MODULES
           if m.startswith("celproj.projection.models")
           for t, _, line in imports_of(m) if t.startswith("celproj.projection.paths")]
    assert not bad, "\n".join(bad)


#: The pipeline driver runs a draw from a DrawState and the draw's inputs: it never sees the
#: GL context (docs/architecture.md, "Pipeline").
DRIVER = ("gpuemu.pipeline.driver", "gpuemu.pipeline.driver_fused",
          "gpuemu.pipeline.driver_prims", "gpuemu.pipeline.draw_state")


def _reachable(start: str) -> set:
    graph, seen, todo = _graph(), set(), [start]
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        todo.extend(graph.get(m, ()))
    return seen


def test_the_driver_never_imports_the_context():
    for m in DRIVER:
        assert m in MODULES
        bad = sorted(t for t in _reachable(m) if t == "gpuemu.context"
                     or t == "gpuemu.api" or t.startswith("gpuemu.api."))
        assert not bad, f"{m} reaches {bad}"


def test_the_driver_never_names_the_context():
    # nor does it take one as an argument (a name, not an import, would hide it from the walk)
    for m in DRIVER:
        tree = ast.parse(MODULES[m][0].read_text(encoding="utf-8"))
        names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)} | \
            {n.arg for n in ast.walk(tree) if isinstance(n, ast.arg)}
        assert not names & {"Context", "ctx", "context"}, m
