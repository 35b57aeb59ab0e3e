"""The stub file lists exactly what the native module exports."""

from __future__ import annotations

import ast
from pathlib import Path

import slipctl
from slipctl import _slipctl

STUB = Path(slipctl.__file__).with_name("_slipctl.pyi")


def stub_names() -> tuple[set[str], dict[str, set[str]]]:
    tree = ast.parse(STUB.read_text())
    top: set[str] = set()
    members: dict[str, set[str]] = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            top.add(node.name)
            names = set()
            for item in node.body:
                if isinstance(item, ast.FunctionDef) and not item.name.startswith("_"):
                    names.add(item.name)
                elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                    names.add(item.target.id)
            members[node.name] = names
        elif isinstance(node, ast.FunctionDef):
            top.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            top.add(node.target.id)
    return top, members


def test_module_names_match_stub():
    top, _ = stub_names()
    runtime = {n for n in dir(_slipctl) if not n.startswith("_")} | {"__version__"}
    assert top == runtime


def test_class_members_exist():
    _, members = stub_names()
    instances = {"ControllerConfig": _slipctl.ControllerConfig()}
    for cls, names in members.items():
        obj = instances.get(cls, getattr(_slipctl, cls))
        missing = [n for n in names if not hasattr(obj, n)]
        assert not missing, (cls, missing)


def test_package_reexports_the_controller_api():
    for name in ("Controller", "ControllerConfig", "jacobian", "slip_coefficients", "ConfigError"):
        assert getattr(slipctl, name) is getattr(_slipctl, name)
