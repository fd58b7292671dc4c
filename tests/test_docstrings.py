"""Every function of the public API has a numpydoc docstring with Parameters and Returns (issue 18)."""

from __future__ import annotations

import importlib
import inspect

import pytest

# The public API: jigsolve's own names and what each stage's package exports.
PUBLIC_MODULES = ("jigsolve.api", "jigsolve.assemble", "jigsolve.match", "jigsolve.synth", "jigsolve.verify",
                  "jigsolve.vision", "jigsolve.outputs", "jigsolve.model", "jigsolve.score", "jigsolve.evaluate",
                  "jigsolve.files")


def _public_callables():
    for name in PUBLIC_MODULES:
        module = importlib.import_module(name)
        for attr in module.__all__:
            obj = getattr(module, attr)
            if inspect.isfunction(obj):
                yield f"{name}.{attr}", obj
            elif inspect.isclass(obj):
                for meth_name, meth in vars(obj).items():
                    if inspect.isfunction(meth) and not meth_name.startswith("_"):
                        yield f"{name}.{attr}.{meth_name}", meth


def _missing_sections(func) -> list[str]:
    doc = inspect.getdoc(func) or ""
    sig = inspect.signature(func)
    params = [p for p in sig.parameters if p not in ("self", "cls")]
    missing = []
    if not doc:
        return ["docstring"]
    if params and "Parameters\n----------" not in doc:
        missing.append("Parameters")
    returns_none = sig.return_annotation in (None, "None")
    if not returns_none and "Returns\n-------" not in doc and "Yields\n------" not in doc:
        missing.append("Returns")
    return missing


def test_every_public_module_declares_its_api():
    for name in PUBLIC_MODULES:
        assert getattr(importlib.import_module(name), "__all__", None), f"{name} has no __all__"


@pytest.mark.parametrize("qualname,func", list(_public_callables()), ids=lambda v: v if isinstance(v, str) else "")
def test_numpydoc_sections(qualname, func):
    assert not _missing_sections(func), f"{qualname}: no {' and no '.join(_missing_sections(func))} section"


def test_the_check_fails_on_a_bare_docstring():
    def bare(x: int) -> int:
        """Only a summary."""
        return x

    assert _missing_sections(bare) == ["Parameters", "Returns"]
