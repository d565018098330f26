"""One registry for every name -> object table of dlam: variants, protocols, presets, sources.

A :class:`Registry` is a read-only :class:`~collections.abc.Mapping` from names to objects,
filled by decorator registration (:meth:`Registry.register`), plain :meth:`Registry.add`, or
:meth:`Registry.add_lazy` with a dotted path imported on first lookup (how optional extras such
as LIBERO or robosuite stay unimported until chosen, as LeRobot's policy factory does). Looking
up an unknown name raises :class:`UnknownNameError`, whose message lists the valid names.

Example::

    >>> from dlam.registry import Registry
    >>> COLORS = Registry("color")
    >>> @COLORS.register("red")
    ... def red() -> str:
    ...     return "#f00"
    >>> COLORS.add("green", "#0f0")
    '#0f0'
    >>> COLORS["red"]()
    '#f00'
    >>> sorted(COLORS)
    ['green', 'red']
    >>> COLORS["blue"]
    Traceback (most recent call last):
    ...
    dlam.registry.UnknownNameError: unknown color 'blue'; valid colors: ['green', 'red']
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

__all__ = ["Registry", "UnknownNameError"]

T = TypeVar("T")
F = TypeVar("F")


class UnknownNameError(KeyError, ValueError):
    """A name the registry does not hold; the message lists the valid names.

    Both a :class:`KeyError` (what a mapping lookup raises, so ``name in registry`` and
    ``registry.get(name)`` work) and a :class:`ValueError` (what a bad config value raises).
    """

    def __str__(self) -> str:
        # KeyError's own __str__ shows the repr of its argument (quotes and escapes)
        return str(self.args[0]) if self.args else ""


@dataclass(frozen=True)
class _LazyEntry:
    """An entry imported on first lookup: ``module`` and the attribute path inside it."""

    module: str
    attribute: str
    install_hint: str | None

    def load(self, kind: str, name: str) -> Any:
        try:
            obj: Any = importlib.import_module(self.module)
        except ModuleNotFoundError as err:
            if self.install_hint is None:
                raise
            raise ImportError(
                f"{kind} {name!r} needs {err.name!r}, which is not installed; {self.install_hint}"
            ) from err
        for part in self.attribute.split("."):
            obj = getattr(obj, part)
        return obj


class Registry(Mapping[str, T]):
    """A read-only mapping of names to objects, filled by registration.

    Iteration follows registration order; ``sorted(registry)``, ``name in registry``,
    ``registry[name]``, ``registry.get(name)``, ``dict(registry)`` work as on a ``dict``.

    Args:
        kind (str): what a name names, used in error messages (``"variant"``,
            ``"MetaWorld preset"``).

        entries (mapping of str to object, optional): entries to register at once, in order
            (a table of presets); :meth:`register` and :meth:`add` add more.

    Keyword Args:
        plural (str, optional): the plural of ``kind`` in error messages. Defaults to
            ``kind + "s"``.
    """

    def __init__(
        self, kind: str, entries: Mapping[str, T] | None = None, *, plural: str | None = None
    ) -> None:
        self.kind = kind
        self.plural = plural or f"{kind}s"
        self._entries: dict[str, Any] = {}
        for name, obj in (entries or {}).items():
            self.add(name, obj)

    def add(self, name: str, obj: T) -> T:
        """Registers ``obj`` under ``name`` and returns it.

        Raises:
            ValueError: ``name`` is already registered.
        """
        if name in self._entries:
            raise ValueError(
                f"{self.kind} {name!r} is already registered; registered {self.plural}: "
                f"{self.names()}"
            )
        self._entries[name] = obj
        return obj

    def add_lazy(self, name: str, target: str, *, install_hint: str | None = None) -> None:
        """Registers the object at ``target``, imported on the first lookup of ``name``.

        Args:
            name (str): the name.
            target (str): ``"package.module:attribute"`` (the attribute may be dotted).

        Keyword Args:
            install_hint (str, optional): how to install what a missing module belongs to;
                given, a missing module raises :class:`ImportError` naming the entry and the
                hint.

        Raises:
            ValueError: ``name`` is already registered, or ``target`` has no ``":"``.
        """
        module, sep, attribute = target.partition(":")
        if not sep or not module or not attribute:
            raise ValueError(f"target must be 'package.module:attribute', got {target!r}")
        self.add(name, _LazyEntry(module, attribute, install_hint))

    def register(self, name: str) -> Callable[[F], F]:
        """Decorator registering the decorated function or class under ``name``.

        Example::

            @SOURCES.register("metaworld")
            def collect_metaworld(path, **options): ...
        """

        def decorate(obj: F) -> F:
            self.add(name, obj)  # type: ignore[arg-type]
            return obj

        return decorate

    def names(self) -> list[str]:
        """The registered names, sorted."""
        return sorted(self._entries)

    def unknown(self, name: Any) -> UnknownNameError:
        """The error for an unknown ``name``: it names the value and lists the valid names."""
        return UnknownNameError(
            f"unknown {self.kind} {name!r}; valid {self.plural}: {self.names()}"
        )

    def __getitem__(self, name: str) -> T:
        try:
            entry = self._entries[name]
        except (KeyError, TypeError):  # TypeError: an unhashable name
            raise self.unknown(name) from None
        if isinstance(entry, _LazyEntry):
            entry = self._entries[name] = entry.load(self.kind, name)
        return entry

    def __contains__(self, name: object) -> bool:
        try:
            return name in self._entries  # never imports a lazy entry
        except TypeError:
            return False

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"Registry({self.kind!r}, names={list(self._entries)})"
