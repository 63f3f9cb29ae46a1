"""Every function a package exports has a numpydoc docstring with its parameters, result and an example."""

import importlib
import inspect
import pkgutil

import pytest

ROOTS = ["extractors", "sss_kb"]
# the shells over the library: their commands and routes are documented by --help and OpenAPI
SHELLS = ("sss_kb.cli", "sss_kb.api")


def packages() -> list[str]:
    names = list(ROOTS)
    for root in ROOTS:
        names += [m.name for m in pkgutil.walk_packages(importlib.import_module(root).__path__, root + ".") if m.ispkg]
    return [n for n in names if not n.startswith(SHELLS)]


def exported_functions():
    seen = {}
    for name in packages():
        package = importlib.import_module(name)
        for attr in getattr(package, "__all__", []):
            obj = getattr(package, attr)
            if inspect.isfunction(obj) and obj not in seen:
                seen[obj] = f"{name}.{attr}"
    return sorted(seen.items(), key=lambda kv: kv[1])


def missing_sections(fn) -> list[str]:
    doc = inspect.getdoc(fn) or ""
    wanted = ["Returns", "Examples"]
    if inspect.signature(fn).parameters:
        wanted.insert(0, "Parameters")
    lines = doc.splitlines()
    # a numpydoc section is its name over a rule of dashes
    have = {a.strip() for a, b in zip(lines, lines[1:], strict=False) if b.strip() and set(b.strip()) == {"-"}}
    if "Yields" in have:
        have.add("Returns")
    return [s for s in wanted if s not in have]


def test_packages_export_functions():
    assert len(exported_functions()) > 50


@pytest.mark.parametrize("fn, name", [pytest.param(fn, name, id=name) for fn, name in exported_functions()])
def test_exported_function_is_documented(fn, name):
    assert inspect.getdoc(fn), f"{name} has no docstring"
    assert not missing_sections(fn), f"{name} lacks {missing_sections(fn)}"
    assert ">>> " in inspect.getdoc(fn).split("Examples", 1)[-1], f"{name}: its Examples section holds no doctest"
