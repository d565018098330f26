"""Named presets: one word (``preset=NAME``) for the settings of a protocol, in every recipe.

A preset is a file ``dlam/configs/preset/<NAME>.yaml`` holding, per recipe, the overrides that
recipe runs the protocol with, and the protocol's departures from the paper::

    title: "..."
    description: >-
      ...
    departures: ["model_size.fusion=early"]      # reported wherever the preset is used
    experiment: synthetic                         # the experiment record that ran these settings
    recipes:
      pretrain: ["data=synthetic", "model_size.fusion=early", ...]
      evaluate: ["synthetic=true", ...]

On a recipe's command line ``preset=NAME`` is replaced, where it stands, by that recipe's list
followed by ``preset.name=NAME`` and ``preset.departures=[...]`` (the recipe's config records
them, and so the run's saved config and the checkpoint); an override written after it wins, one
before it is overridden::

    python -m dlam.recipes.pretrain preset=synthetic_pan model=alam trainer.steps=300

The expansion happens before hydra composes (a preset sets groups such as ``data=synthetic``,
which hydra does not allow a config group chosen by name to do), so ``hydra.compose`` callers
expand with :func:`expand_preset` themselves. ``compare`` uses the ``evaluate`` list.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

from dlam.configs import config_names, load_yaml

__all__ = [
    "PRESET_GROUP",
    "Preset",
    "PresetError",
    "departures_markdown",
    "expand_preset",
    "load_preset",
    "preset_names",
    "with_preset",
]

#: The folder of this package that holds the presets.
PRESET_GROUP = "preset"
#: Recipes that read another recipe's list.
_SHARED = {"compare": "evaluate"}
_PREFIX = "preset="
_F = TypeVar("_F", bound=Callable[..., Any])


class PresetError(ValueError):
    """An unknown preset, a preset without settings for a recipe, or a malformed preset file."""


@dataclass(frozen=True)
class Preset:
    """One preset file.

    Attributes:
        name: the file name (``preset=<name>``).
        title: one line.
        description: what the protocol is and why.
        departures: the settings that depart from the paper, as ``key=value`` strings.
        recipes: ``{recipe: overrides}``.
        experiment: the experiment (``dlam/configs/experiment/<name>.yaml``) that ran these
            settings, or ``None``.
    """

    name: str
    title: str
    description: str
    departures: tuple[str, ...]
    recipes: dict[str, tuple[str, ...]]
    experiment: str | None = None

    def overrides(self, recipe: str) -> list[str]:
        """What ``preset=<name>`` stands for on ``recipe``'s command line."""
        key = recipe if recipe in self.recipes else _SHARED.get(recipe, recipe)
        if key not in self.recipes:
            raise PresetError(
                f"preset {self.name!r} has no settings for the {recipe} recipe; it sets "
                f"{sorted(self.recipes)}"
            )
        departures = ",".join(_quoted(d) for d in self.departures)
        return [
            *self.recipes[key],
            f"preset.name={self.name}",
            f"preset.departures=[{departures}]",
        ]


def _quoted(text: str) -> str:
    if "'" in text:
        raise PresetError(f"a departure may not contain a single quote: {text!r}")
    return f"'{text}'"


def departures_markdown(departures: Sequence[str] | None) -> str:
    """A preset's departures as inline code, comma-separated (``"none"`` for none): how the
    reports, the model card and the results pages list them."""
    return ", ".join(f"`{d}`" for d in departures or ()) or "none"


def preset_names() -> list[str]:
    """The presets shipped with the package, sorted."""
    return config_names(PRESET_GROUP)


def load_preset(name: str) -> Preset:
    """Reads ``dlam/configs/preset/<name>.yaml``.

    Raises:
        PresetError: no such preset (the message lists them), or the file lacks a field.
    """
    try:
        raw = load_yaml(PRESET_GROUP, name)
    except FileNotFoundError as err:
        raise PresetError(f"no preset {name!r}; the presets are {preset_names()}") from err
    missing = [k for k in ("title", "description", "departures", "recipes") if k not in raw]
    if missing:
        raise PresetError(f"preset {name!r} lacks {missing}")
    recipes = raw["recipes"]
    if not isinstance(recipes, dict) or not all(isinstance(v, list) for v in recipes.values()):
        raise PresetError(f"preset {name!r}: recipes must map a recipe to a list of overrides")
    preset_keys = [o for v in recipes.values() for o in v if o.split("=", 1)[0] == "preset"]
    if preset_keys:
        raise PresetError(f"preset {name!r} may not itself choose a preset: {preset_keys}")
    return Preset(
        name=name,
        title=str(raw["title"]),
        description=str(raw["description"]).strip(),
        departures=tuple(str(d) for d in raw["departures"]),
        recipes={k: tuple(str(o) for o in v) for k, v in recipes.items()},
        experiment=raw.get("experiment"),
    )


def expand_preset(overrides: Sequence[str], recipe: str) -> list[str]:
    """``overrides`` with ``preset=NAME`` replaced, in place, by the preset's list for ``recipe``.

    Args:
        overrides: command-line overrides (hydra flags such as ``--cfg job`` pass through).
        recipe: the recipe's name (``collect``, ``pretrain``, ``evaluate``, ``compare``).

    Raises:
        PresetError: two ``preset=`` overrides, an unknown preset, or one without ``recipe``.
    """
    chosen = [i for i, o in enumerate(overrides) if o.startswith(_PREFIX)]
    if not chosen:
        return list(overrides)
    if len(chosen) > 1:
        raise PresetError(f"one preset per run: got {[overrides[i] for i in chosen]}")
    (i,) = chosen
    preset = load_preset(overrides[i][len(_PREFIX) :])
    return [*overrides[:i], *preset.overrides(recipe), *overrides[i + 1 :]]


def with_preset(recipe: str) -> Callable[[_F], _F]:
    """Decorates a ``@hydra.main`` entry point so that its command line may hold ``preset=NAME``.

    Called without arguments (as a console script), the entry point's ``sys.argv`` is expanded by
    :func:`expand_preset` before hydra reads it; a call with a config passes through.
    """

    def decorate(entry: _F) -> _F:
        @functools.wraps(entry)
        def main(*args: Any, **kwargs: Any) -> Any:
            if not args and not kwargs:
                sys.argv[1:] = expand_preset(sys.argv[1:], recipe)
            return entry(*args, **kwargs)

        return main  # type: ignore[return-value]

    return decorate
