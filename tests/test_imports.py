"""Every module of the package imports, and every package's ``__all__`` names exist."""

import importlib
import pkgutil

import pytest

import dlam

MODULES = sorted(m.name for m in pkgutil.walk_packages(dlam.__path__, prefix="dlam."))


@pytest.mark.parametrize("name", MODULES)
def test_module_imports(name):
    module = importlib.import_module(name)
    missing = [n for n in getattr(module, "__all__", ()) if not hasattr(module, n)]
    assert not missing, f"{name}.__all__ lists names it does not define: {missing}"
