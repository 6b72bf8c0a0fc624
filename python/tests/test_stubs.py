"""python/apapf/_core.pyi describes the compiled module exactly: every stub name
exists in the binary, and every public name of the binary has a stub."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import apapf
from apapf import _core

STUB = Path(apapf.__file__).with_name("_core.pyi")


def stub_names() -> tuple[set[str], dict[str, set[str]]]:
    tree = ast.parse(STUB.read_text())
    top: set[str] = set()
    members: dict[str, set[str]] = {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            top.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            top.add(node.target.id)
        if isinstance(node, ast.ClassDef):
            members[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
    return top, members


def test_every_stub_exists_in_the_binary():
    top, members = stub_names()
    missing = sorted(n for n in top if not hasattr(_core, n))
    assert not missing, f"in _core.pyi but not in the binary: {missing}"
    for cls, names in members.items():
        gone = sorted(n for n in names if not hasattr(getattr(_core, cls), n))
        assert not gone, f"{cls}: stubbed but missing: {gone}"


def test_every_binary_name_has_a_stub():
    top, members = stub_names()
    public = {n for n in dir(_core) if not n.startswith("_")} | {"__version__"}
    assert public - top == set(), f"in the binary but not stubbed: {sorted(public - top)}"
    for cls, names in members.items():
        obj = getattr(_core, cls)
        if not inspect.isclass(obj) or issubclass(obj, BaseException):
            continue
        own = {n for n, v in vars(obj).items() if not n.startswith("_")}
        assert own - names == set(), f"{cls}: not stubbed: {sorted(own - names)}"


def test_exception_hierarchy_matches_stub():
    assert issubclass(_core.InvalidInputError, ValueError)
    assert apapf.InvalidInputError is _core.InvalidInputError
