"""dlam.registry.Registry: registration, mapping behaviour, lazy imports, errors, and the contract
every registry of the package keeps (names are strings, lookups of unknown names list them)."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Mapping

import pytest

from dlam.registry import Registry, UnknownNameError


def _colors() -> Registry:
    colors = Registry("color")
    colors.add("green", "#0f0")

    @colors.register("red")
    def red() -> str:
        return "#f00"

    return colors


class TestRegistry:
    def test_register_and_add(self):
        colors = _colors()
        assert colors["green"] == "#0f0" and colors["red"]() == "#f00"
        assert colors.register("blue")(len) is len  # the decorator returns its argument

    def test_mapping(self):
        colors = _colors()
        assert isinstance(colors, Mapping)
        assert list(colors) == ["green", "red"] and len(colors) == 2  # registration order
        assert colors.names() == sorted(colors) == ["green", "red"]
        assert "green" in colors and "blue" not in colors and ["green"] not in colors
        assert colors.get("blue") is None and colors.get("green") == "#0f0"
        assert dict(colors) == {"green": "#0f0", "red": colors["red"]}
        assert "color" in repr(colors) and "green" in repr(colors)

    def test_unknown_name_lists_valid_names(self):
        colors = _colors()
        with pytest.raises(UnknownNameError) as info:
            colors["blue"]
        assert str(info.value) == "unknown color 'blue'; valid colors: ['green', 'red']"
        assert isinstance(info.value, KeyError) and isinstance(info.value, ValueError)
        with pytest.raises(UnknownNameError, match=r"unknown color \['blue'\]"):
            colors[["blue"]]  # unhashable

    def test_plural(self):
        presets = Registry("MetaWorld preset", plural="presets")
        with pytest.raises(ValueError, match=r"unknown MetaWorld preset 'x'; valid presets: \[\]"):
            presets["x"]

    def test_duplicate_name(self):
        colors = _colors()
        with pytest.raises(ValueError, match=r"color 'red' is already registered.*'green'"):
            colors.add("red", "#e00")
        with pytest.raises(ValueError, match="already registered"):
            colors.add_lazy("green", "json:dumps")

    def test_read_only(self):
        colors = _colors()
        with pytest.raises(TypeError):
            colors["green"] = "#0e0"  # type: ignore[index]


class TestLazyEntries:
    def test_imported_on_first_lookup(self):
        sys.modules.pop("wave", None)
        modules = Registry("module")
        modules.add_lazy("wave", "wave:open")
        modules.add_lazy("nested", "json:decoder.JSONDecoder")
        assert "wave" in modules and "wave" not in sys.modules  # membership does not import
        assert list(modules) == ["wave", "nested"]
        import json.decoder

        assert modules["nested"] is json.decoder.JSONDecoder
        opened = modules["wave"]
        assert "wave" in sys.modules and opened is sys.modules["wave"].open
        assert modules["wave"] is opened  # resolved once

    def test_missing_module(self):
        modules = Registry("simulator")
        modules.add_lazy("plain", "dlam_no_such_module:thing")
        modules.add_lazy("extra", "dlam_no_such_module:thing", install_hint="pip install it")
        with pytest.raises(ModuleNotFoundError):
            modules["plain"]
        with pytest.raises(ImportError, match=r"simulator 'extra' needs 'dlam_no_such_module'.*it"):
            modules["extra"]

    @pytest.mark.parametrize("target", ["json.dumps", ":dumps", "json:"])
    def test_bad_target(self, target):
        with pytest.raises(ValueError, match="package.module:attribute"):
            Registry("thing").add_lazy("x", target)


#: Every registry of the package, as ``"module:name"``.
PACKAGE_REGISTRIES = (
    "dlam.data:COLLECTION_SOURCES",
    "dlam.envs:LIBERO_PRESETS",
    "dlam.envs:METAWORLD_PRESETS",
    "dlam.eval:POLICY_BENCHMARKS",
    "dlam.eval.libero_protocol:LIBERO_POLICY_PROTOCOLS",
    "dlam.eval.policy_protocol:POLICY_PROTOCOLS",
    "dlam.training:DATA_SOURCES",
    "dlam.variants:VARIANTS",
)


@pytest.mark.parametrize("target", PACKAGE_REGISTRIES)
def test_package_registries(target):
    """Every registry of the package is a Registry of string names rejecting unknown ones."""
    module, _, name = target.partition(":")
    registry = getattr(importlib.import_module(module), name)
    assert isinstance(registry, Registry) and len(registry) > 0
    assert all(isinstance(key, str) for key in registry)
    with pytest.raises(UnknownNameError, match=r"unknown .*'no-such-name'; valid"):
        registry["no-such-name"]
