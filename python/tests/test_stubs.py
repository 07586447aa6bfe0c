"""The type stubs `_ahpf.pyi` list exactly the native module's names."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import ahpf
from ahpf import _ahpf

STUB = Path(ahpf.__file__).with_name("_ahpf.pyi")


def _stub_tree():
    return ast.parse(STUB.read_text(encoding="utf-8"))


def _public(names):
    return {n for n in names if not n.startswith("_") or n in ("__version__",)}


def _module_level_names(tree):
    names = {}
    aliases = set()
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            names[node.name] = node
        elif isinstance(node, ast.FunctionDef):
            names[node.name] = node
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names[node.target.id] = node
        elif isinstance(node, ast.Assign):
            aliases.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return names, aliases


def test_stub_exists_and_py_typed_is_shipped():
    assert STUB.exists()
    assert STUB.with_name("py.typed").exists()


def test_module_names_match_the_stub():
    names, _aliases = _module_level_names(_stub_tree())
    module = _public(n for n in dir(_ahpf) if not n.startswith("__") or n == "__version__")
    assert set(names) == module


def test_class_members_match_the_stub():
    names, _ = _module_level_names(_stub_tree())
    for cname, node in names.items():
        if not isinstance(node, ast.ClassDef):
            continue
        cls = getattr(_ahpf, cname)
        stub_members = {
            n.name for n in node.body if isinstance(n, ast.FunctionDef) and n.name != "__init__"
        } | {n.target.id for n in node.body if isinstance(n, ast.AnnAssign)}
        base = set(dir(ValueError if issubclass(cls, BaseException) else object))
        actual = {n for n in dir(cls) if n not in base and not (n.startswith("__") and n.endswith("__"))}
        if issubclass(cls, BaseException):
            # `argument`/`kind` are set on instances only.
            actual |= {"argument", "kind"} if cname == "StepError" else set()
        assert stub_members == actual, cname


def test_functions_have_the_stubbed_parameters():
    names, _ = _module_level_names(_stub_tree())
    for fname, node in names.items():
        if not isinstance(node, ast.FunctionDef):
            continue
        sig = inspect.signature(getattr(_ahpf, fname))
        stub_params = [a.arg for a in node.args.args + node.args.kwonlyargs]
        assert list(sig.parameters) == stub_params, fname


def test_methods_have_the_stubbed_parameters():
    names, _ = _module_level_names(_stub_tree())
    for cname, node in names.items():
        if not isinstance(node, ast.ClassDef) or issubclass(getattr(_ahpf, cname), BaseException):
            continue
        cls = getattr(_ahpf, cname)
        for fn in node.body:
            if not isinstance(fn, ast.FunctionDef) or any(
                isinstance(d, ast.Name) and d.id == "property" for d in fn.decorator_list
            ):
                continue
            stub_params = [a.arg for a in fn.args.args + fn.args.kwonlyargs]
            if stub_params and stub_params[0] == "self":
                stub_params = stub_params[1:]
            target = cls if fn.name == "__init__" else getattr(cls, fn.name)
            sig = inspect.signature(target)
            params = [p for p in sig.parameters if p != "self"]
            assert params == stub_params, f"{cname}.{fn.name}"


def test_package_exports_resolve():
    for name in ahpf.__all__:
        assert hasattr(ahpf, name), name
