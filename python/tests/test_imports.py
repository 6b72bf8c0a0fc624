"""The package's import structure: no module-level import cycle between its
modules, and no module imports another's private names."""

from __future__ import annotations

import ast
from pathlib import Path

import apapf

PACKAGE = Path(apapf.__file__).parent


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in PACKAGE.rglob("*.py")}
#: Compiled modules (the binding), known by their stubs.
EXTENSIONS = {module_name(p) for p in PACKAGE.rglob("*.pyi")}


def imports(name: str, *, top_level_only: bool) -> list[tuple[str, list[str]]]:
    """(imported module, imported names) of every ``import`` / ``from ... import``
    in module ``name`` that stays inside the package."""
    path = MODULES[name]
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    found = []
    for node in nodes:
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[: len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            if base.split(".")[0] != "apapf":
                continue
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                # `from . import maps` imports the module apapf.maps.
                found.append((sub, []) if sub in MODULES or sub in EXTENSIONS else (base, [alias.name]))
        elif isinstance(node, ast.Import):
            found += [(a.name, []) for a in node.names if a.name.split(".")[0] == "apapf"]
    return found


def test_no_module_level_import_cycle():
    # Importing names from a package (`from . import Scenario`) is an edge to its
    # __init__, which is how `anytime` once depended on being imported last.
    graph = {name: {m for m, _ in imports(name, top_level_only=True) if m in MODULES and m != name} for name in MODULES}

    def cycle_from(node: str, path: list[str]) -> list[str] | None:
        for nxt in sorted(graph[node]):
            if nxt in path:
                return path[path.index(nxt) :] + [nxt]
            found = cycle_from(nxt, path + [nxt])
            if found:
                return found
        return None

    for name in sorted(graph):
        assert cycle_from(name, [name]) is None, " -> ".join(cycle_from(name, [name]))


def test_no_private_names_imported_across_modules():
    offenders = []
    for name in MODULES:
        for module, names in imports(name, top_level_only=False):
            if module in MODULES and module != name:
                offenders += [f"{name}: {module}.{n}" for n in names if n.startswith("_") and n != "__version__"]
    assert not offenders, offenders
