"""The package's layering: no module imports one of a higher layer, none forms an import cycle.

Layers from the ground up (docs/guide/architecture.md): the contracts (errors, space,
objectives), the numerical kernels (designs of experiments, Pareto, surrogates, the
store), the simulation layer, the physical models, the method's stages, the study
file and the study, and at the top the readers (report, compare, dashboard) and the
command line. Imports inside function bodies count as much as those at the top.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "chassisopt"

#: top-level module or sub-package -> layer; a module may import its own layer or a lower one
LAYERS: dict[str, int] = {
    "errors": 0, "space": 0, "objectives": 0, "_version": 0, "data": 0, "progress": 0, "threads": 0,
    "doe": 1, "pareto": 1, "surrogates": 1, "store": 1, "iso2631": 1,
    "simulate": 2,
    "vehicle": 3, "problems": 3, "registry": 3,
    "records": 4, "reduce": 4, "search": 4, "robust": 4, "verify": 4, "decide": 4, "screening": 4,
    "optimise": 4, "infill": 4, "front": 4,
    "studyfile": 5, "templates": 5,
    "study": 6,
    "report": 7, "compare": 7, "dashboard": 7, "interchange": 7,
    "cli": 8, "__main__": 8, "__init__": 8,
}
LAYER_NAMES = ["contracts", "kernels", "simulation", "models", "method", "study file", "study", "readers", "cli"]


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _type_only(tree: ast.AST) -> set[int]:
    """Ids of the import nodes under ``if TYPE_CHECKING:`` (annotations only: never run)."""
    out: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and getattr(node.test, "id", getattr(node.test, "attr", "")) == "TYPE_CHECKING":
            out.update(id(n) for child in node.body for n in ast.walk(child))
    return out


def _imports(path: Path, source: str | None = None, *, runtime: bool = False) -> list[tuple[int, str]]:
    """(line, absolute module) for every import of a chassisopt module in *path* (or *source*).

    With *runtime*, imports made only for type checkers are left out.
    """
    tree = ast.parse(source if source is not None else path.read_text(encoding="utf-8"))
    skip = _type_only(tree) if runtime else set()
    package = _module_name(path).split(".")
    if path.name != "__init__.py":
        package = package[:-1]
    found = []
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names if a.name.split(".")[0] == "chassisopt"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[:len(package) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.split(".")[0] != "chassisopt":
                continue
            if node.module is None or mod == "chassisopt":  # from . import a, b: each a module
                found += [(node.lineno, f"{mod}.{a.name}") for a in node.names]
            else:
                found.append((node.lineno, mod))
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", "")) \
                == "import_module" and node.args and isinstance(node.args[0], ast.Constant):
            name = str(node.args[0].value)
            if name.split(".")[0] == "chassisopt":
                found.append((node.lineno, name))
    return found


def _layer(module: str) -> tuple[str, int]:
    top = module.split(".")[1] if "." in module else "__init__"
    if top not in LAYERS:
        raise KeyError(f"{module}: {top!r} has no layer in tests/test_layers.py LAYERS; give it one")
    return top, LAYERS[top]


def violations(files: list[tuple[Path, str | None]] | None = None) -> list[str]:
    """Every import that goes up a layer, as ``file:line: a (layer) imports b (layer)``."""
    files = files if files is not None else [(p, None) for p in sorted(PACKAGE.rglob("*.py"))]
    out = []
    for path, source in files:
        here = _module_name(path)
        top, level = _layer(here)
        for line, target in _imports(path, source):
            other, other_level = _layer(target)
            if other_level > level:
                out.append(f"{path.relative_to(PACKAGE.parent)}:{line}: {top} ({LAYER_NAMES[level]}) imports "
                           f"{target} ({LAYER_NAMES[other_level]})")
    return out


def cycles() -> list[list[str]]:
    """Import cycles between the package's modules (strongly connected components of more than one)."""
    graph: dict[str, set[str]] = {}
    modules = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    for name, path in modules.items():
        deps = set()
        for _, target in _imports(path, runtime=True):
            while target and target not in modules:  # `from pkg.mod import name` where name is not a module
                target = target.rpartition(".")[0]
            if target and target != name and not name.startswith(target + "."):
                deps.add(target)
        graph[name] = deps
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:  # Tarjan's algorithm
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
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
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_no_module_imports_a_higher_layer():
    assert violations() == []


def test_no_import_cycle():
    # a package's __init__ re-exporting its modules is not a cycle: only module-to-module edges count
    assert [c for c in cycles() if not _init_only(c)] == []


def _init_only(component: list[str]) -> bool:
    """A cycle that runs only through a package's own ``__init__`` and its modules (re-exports)."""
    packages = {m for m in component if (PACKAGE.parent / m.replace(".", "/") / "__init__.py").exists()}
    return bool(packages) and all(any(m == p or m.startswith(p + ".") for p in packages) for m in component)


def test_an_inverted_import_is_caught():
    # the simulation layer importing the study: the check must name the file, the line and both layers
    fake = PACKAGE / "simulate" / "engine.py"
    source = "from __future__ import annotations\n\ndef f():\n    from ..study import Study\n    return Study\n"
    found = violations([(fake, source)])
    assert found == ["chassisopt/simulate/engine.py:4: simulate (simulation) imports chassisopt.study (study)"]
    # and an absolute import of a reader from the method layer
    fake = PACKAGE / "verify.py"
    found = violations([(fake, "import chassisopt.report.html\n")])
    assert found == ["chassisopt/verify.py:1: verify (method) imports chassisopt.report.html (readers)"]


def test_an_unplaced_module_is_named():
    with pytest.raises(KeyError, match="'newthing' has no layer"):
        _layer("chassisopt.newthing")


READERS = ("report", "dashboard", "compare", "interchange", "cli")


def private_uses(files: list[tuple[Path, str | None]] | None = None) -> list[str]:
    """Readers' uses of another module's private names: ``from m import _x`` and ``obj._x`` (not self's)."""
    files = files if files is not None else [
        (p, None) for p in sorted(PACKAGE.rglob("*.py")) if _layer(_module_name(p))[0] in READERS]
    out = []
    for path, source in files:
        tree = ast.parse(source if source is not None else path.read_text(encoding="utf-8"))
        where = path.relative_to(PACKAGE.parent)
        # private names this file defines itself (methods, fields set on self) are its own business
        own = {n.name for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
        own |= {t.attr for n in ast.walk(tree) if isinstance(n, (ast.Assign, ast.AnnAssign))
                for t in (n.targets if isinstance(n, ast.Assign) else [n.target]) if isinstance(t, ast.Attribute)}
        own |= {t.id for n in ast.walk(tree) if isinstance(n, ast.AnnAssign) for t in [n.target]
                if isinstance(t, ast.Name)}
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module != "__future__":
                out += [f"{where}:{node.lineno}: imports {a.name}" for a in node.names
                        if a.name.startswith("_") and not a.name.startswith("__")]
            elif isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__") \
                    and node.attr not in own \
                    and not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")):
                out.append(f"{where}:{node.lineno}: uses .{node.attr}")
    return out


def test_readers_use_no_private_name_of_another_module():
    assert private_uses() == []


def test_a_private_use_is_caught():
    fake = PACKAGE / "report" / "html.py"
    found = private_uses([(fake, "from ..search import _chunks\n\ndef f(r):\n    return r.store._conn\n")])
    assert found == ["chassisopt/report/html.py:1: imports _chunks", "chassisopt/report/html.py:4: uses ._conn"]
