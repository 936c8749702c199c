"""Write the API reference's pages: one per public module of chassisopt.

A module's page documents what the module defines (``automodule`` with
``:ignore-module-all:``, so that an object re-exported by a package is described
once, where it is defined); a package's page adds a table of the names its
``__all__`` exports, each linked to the page that describes it, and the
package's modules. A module or package is public when no part of its dotted
name starts with an underscore.

The pages are written when the build starts (``builder-inited``) into
``docs/api/generated/``, which is not kept in the repository.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType

PACKAGE = "chassisopt"


@dataclass(frozen=True)
class PublicName:
    """One name of a package's ``__all__``: where it is exported and where it is described."""

    exported: str            #: ``chassisopt.report.open_study``
    target: str | None       #: the described object's full name, ``chassisopt.report.reader.open_study``
    kind: str                #: ``class``, ``function``, ``module`` or ``data``
    documented: bool         #: the object has a docstring of its own (data: always True)


@dataclass
class ModulePage:
    """What one module's page holds."""

    name: str
    is_package: bool
    children: list[str] = field(default_factory=list)
    exports: list[PublicName] = field(default_factory=list)


def public_modules(package: str = PACKAGE) -> list[str]:
    """The dotted names of every public module and sub-package of *package*, *package* first, sorted."""
    root = importlib.import_module(package)
    names = [package]
    for info in pkgutil.walk_packages(root.__path__, package + "."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            names.append(info.name)
    return [package] + sorted(names[1:])


def _defining_module(module: ModuleType, name: str, candidates: list[str]) -> str | None:
    """The public module among *candidates* whose source assigns *name* at top level."""
    pattern = re.compile(rf"^{re.escape(name)}\s*(?::[^=\n]+)?=", re.MULTILINE)
    for candidate in [module.__name__] + candidates:
        try:
            source = inspect.getsource(importlib.import_module(candidate))
        except (OSError, TypeError):
            continue
        if pattern.search(source):
            return candidate
    return None


def exports(module: ModuleType, modules: list[str]) -> list[PublicName]:
    """The names of *module*'s ``__all__`` with the full name of the object each is described as."""
    out = []
    inside = [m for m in modules if m.startswith(module.__name__ + ".")]
    for name in getattr(module, "__all__", []):
        obj = getattr(module, name)
        exported = f"{module.__name__}.{name}"
        if inspect.ismodule(obj):
            target = obj.__name__ if obj.__name__ in modules else None
            out.append(PublicName(exported, target, "module", bool((obj.__doc__ or "").strip())))
        elif inspect.isclass(obj) or inspect.isfunction(obj):
            target = f"{obj.__module__}.{obj.__qualname__}"
            if obj.__module__ not in modules:  # defined in a private module: described where it is exported
                target = exported
            kind = "class" if inspect.isclass(obj) else "function"
            out.append(PublicName(exported, target, kind, bool((obj.__doc__ or "").strip())))
        else:
            where = _defining_module(module, name, inside)
            out.append(PublicName(exported, f"{where}.{name}" if where else None, "data", True))
    return out


def pages(package: str = PACKAGE) -> list[ModulePage]:
    """One :class:`ModulePage` per public module of *package*."""
    modules = public_modules(package)
    out = []
    for name in modules:
        module = importlib.import_module(name)
        is_package = hasattr(module, "__path__")
        depth = name.count(".") + 1
        children = [m for m in modules if m.startswith(name + ".") and m.count(".") + 1 == depth + 1]
        out.append(ModulePage(name, is_package, children, exports(module, modules) if is_package else []))
    return out


def _rst(page: ModulePage) -> str:
    lines = [page.name, "=" * len(page.name), "", f".. automodule:: {page.name}", "   :members:",
             "   :ignore-module-all:", "   :show-inheritance:", ""]
    # a name defined in a private module (``__version__``) is described on the package's page
    private = [e for e in page.exports if e.kind != "module" and e.target == e.exported]
    for e in private:
        directive = "autoclass" if e.kind == "class" else "autofunction"
        lines += [f".. {directive}:: {e.exported}", ""]
    listed = [e for e in page.exports if e.kind in ("class", "function") or (e.kind == "data" and e.target)]
    if listed:
        lines += [".. rubric:: Public names", "", f"Exported by ``{page.name}`` (``__all__``); each links to "
                  "the page of the module that defines it.", "",
                  ".. currentmodule:: None", "",  # the table's full names are not relative to this page's module
                  ".. autosummary::", ""]
        lines += [f"   ~{e.target}" for e in listed]
        lines.append("")
    if page.children:
        lines += [".. rubric:: Modules", "", ".. toctree::", "   :maxdepth: 1", ""]
        lines += [f"   {child}" for child in page.children]
        lines.append("")
    return "\n".join(lines)


def write_pages(folder: Path, package: str = PACKAGE) -> list[Path]:
    """Write one ``.rst`` page per public module into *folder*; files of modules that are gone are removed."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for page in pages(package):
        path = folder / f"{page.name}.rst"
        text = _rst(page)
        if not path.exists() or path.read_text(encoding="utf-8") != text:  # unchanged pages keep their build
            path.write_text(text, encoding="utf-8")
        written.append(path)
    for stale in set(folder.glob("*.rst")) - set(written):
        stale.unlink()
    return written


def _on_builder_inited(app) -> None:  # noqa: ANN001  (sphinx.application.Sphinx)
    write_pages(Path(app.srcdir) / "api" / "generated")


def setup(app) -> dict:  # noqa: ANN001
    """Sphinx extension entry point."""
    app.connect("builder-inited", _on_builder_inited)
    app.connect("autodoc-process-docstring", _on_docstring, priority=600)  # after numpydoc's (500)
    return {"parallel_read_safe": True, "parallel_write_safe": True}


# --------------------------------------------------------------------------- docstrings as reST
#: ``|x|`` (an absolute value) outside inline literals; reST would read it as a substitution
_BARS = re.compile(r"(?<![\\|\w])\|(?=\S)([^|\n]*?\S)\|(?![|\w])")
#: ``n_features_in_`` (a fitted attribute) outside inline literals; reST would read it as a link
_TRAILING = re.compile(r"\b([A-Za-z]\w*?)_(?=[\s,.;:)\]]|$)")
_LITERAL = re.compile(r"(``.+?``|`[^`]+`_?|:\w+:`[^`]+`)")


def escape_docstring_line(line: str) -> str:
    """*line* with the absolute-value bars and trailing underscores that reST misreads escaped.

    Inline literals and roles are left as they are.

    Examples
    --------
    >>> escape_docstring_line("mean |%err| of ``Y_``; n_outputs_ is learned")
    'mean \\\\|%err\\\\| of ``Y_``; n_outputs\\\\_ is learned'
    """
    if line.lstrip().startswith(("+-", "+=")):  # a grid table's border
        return line
    parts = _LITERAL.split(line)
    for i in range(0, len(parts), 2):  # the even parts lie outside literals and roles
        parts[i] = _TRAILING.sub(r"\1\\_", _BARS.sub(r"\\|\1\\|", parts[i]))
    return "".join(parts)


def _on_docstring(app, what, name, obj, options, lines: list[str]) -> None:  # noqa: ANN001
    in_block = False
    for i, line in enumerate(lines):
        stripped = line.strip()
        if in_block and stripped and not line.startswith((" ", "\t")):
            in_block = False
        if not in_block:
            lines[i] = escape_docstring_line(line)
        if stripped.endswith("::") or stripped.startswith(">>>") or stripped.startswith(".. code"):
            in_block = True
