"""MetaWorld task and camera catalogue: MT50 / MT10 names, difficulty tiers, camera names.

Task names are the MetaWorld v3 names without the ``-v3`` suffix (``"reach"``,
``"peg-insert-side"``); :func:`canonical_task` also accepts the suffixed form. Everything here
is plain data, so names can be validated before any simulator is built.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = [
    "FLIPPED_CAMERAS",
    "METAWORLD_CAMERAS",
    "METAWORLD_TIERS",
    "MT10_TASKS",
    "MT50_TASKS",
    "TASK_SUFFIX",
    "canonical_task",
    "validate_cameras",
]

#: Suffix of the MetaWorld 3.x environment ids (``"reach-v3"``).
TASK_SUFFIX = "-v3"

#: The 50 MT50 tasks, in MetaWorld's own order (``metaworld.env_dict.MT50_V3``).
MT50_TASKS: tuple[str, ...] = (
    "assembly", "basketball", "bin-picking", "box-close", "button-press-topdown",
    "button-press-topdown-wall", "button-press", "button-press-wall", "coffee-button",
    "coffee-pull", "coffee-push", "dial-turn", "disassemble", "door-close", "door-lock",
    "door-open", "door-unlock", "hand-insert", "drawer-close", "drawer-open", "faucet-open",
    "faucet-close", "hammer", "handle-press-side", "handle-press", "handle-pull-side",
    "handle-pull", "lever-pull", "pick-place-wall", "pick-out-of-hole", "pick-place",
    "plate-slide", "plate-slide-side", "plate-slide-back", "plate-slide-back-side",
    "peg-insert-side", "peg-unplug-side", "soccer", "stick-push", "stick-pull", "push",
    "push-wall", "push-back", "reach", "reach-wall", "shelf-place", "sweep-into", "sweep",
    "window-open", "window-close",
)  # fmt: skip

#: The 10 MT10 tasks, in MetaWorld's order (``metaworld.env_dict.MT10_V3``).
MT10_TASKS: tuple[str, ...] = (
    "reach", "push", "pick-place", "door-open", "drawer-open", "drawer-close",
    "button-press-topdown", "peg-insert-side", "window-open", "window-close",
)  # fmt: skip

#: Difficulty tiers used by VLA papers (28 / 11 / 6 / 5 tasks); the MT50 headline number is
#: the macro-average of the four tier means.
METAWORLD_TIERS: dict[str, tuple[str, ...]] = {
    "easy": (
        "button-press", "button-press-topdown", "button-press-topdown-wall", "button-press-wall",
        "coffee-button", "dial-turn", "door-close", "door-lock", "door-open", "door-unlock",
        "drawer-close", "drawer-open", "faucet-close", "faucet-open", "handle-press",
        "handle-press-side", "handle-pull", "handle-pull-side", "lever-pull", "plate-slide",
        "plate-slide-back", "plate-slide-back-side", "plate-slide-side", "reach", "reach-wall",
        "window-close", "window-open", "peg-unplug-side",
    ),
    "medium": (
        "basketball", "bin-picking", "box-close", "coffee-pull", "coffee-push", "hammer",
        "peg-insert-side", "push-wall", "soccer", "sweep", "sweep-into",
    ),
    "hard": ("assembly", "hand-insert", "pick-out-of-hole", "pick-place", "push", "push-back"),
    "very_hard": ("shelf-place", "disassemble", "stick-pull", "stick-push", "pick-place-wall"),
}  # fmt: skip

#: Cameras of the MetaWorld Sawyer scene, in model order.
METAWORLD_CAMERAS: tuple[str, ...] = (
    "topview", "corner", "corner2", "corner3", "corner4", "behindGripper", "gripperPOV",
)  # fmt: skip

#: Cameras whose raw frame is rotated by 180 degrees (their image-up axis points down in the
#: world): flip both image axes. A vertical flip alone would leave a mirror image.
FLIPPED_CAMERAS: frozenset[str] = frozenset({"corner", "corner2", "corner3", "corner4"})


def canonical_task(task: str) -> str:
    """Validates a MetaWorld task name and returns it without the ``-v3`` suffix.

    Args:
        task: an MT50 task name, with or without the ``-v3`` suffix (``"reach"``,
            ``"reach-v3"``).

    Returns:
        The bare task name, an element of :data:`MT50_TASKS`.

    Raises:
        ValueError: if the name is not an MT50 task; the message lists the valid names.
    """
    name = task.removesuffix(TASK_SUFFIX) if isinstance(task, str) else task
    if name not in MT50_TASKS:
        raise ValueError(
            f"Unknown MetaWorld task {task!r}. Valid tasks (MT50, optionally with the "
            f"{TASK_SUFFIX!r} suffix): {', '.join(sorted(MT50_TASKS))}."
        )
    return name


def validate_cameras(cameras: str | Sequence[str]) -> tuple[str, ...]:
    """Validates camera names and returns them as a tuple.

    Args:
        cameras: one camera name or a non-empty sequence of distinct names from
            :data:`METAWORLD_CAMERAS`.

    Returns:
        The camera names, in the given order.

    Raises:
        ValueError: if the sequence is empty, has duplicates or an unknown name; the message
            lists the valid names.
    """
    names = (cameras,) if isinstance(cameras, str) else tuple(cameras)
    if not names:
        raise ValueError(f"At least one camera is needed; valid cameras: {METAWORLD_CAMERAS}.")
    unknown = [name for name in names if name not in METAWORLD_CAMERAS]
    if unknown:
        raise ValueError(
            f"Unknown MetaWorld camera(s) {unknown}. Valid cameras: {', '.join(METAWORLD_CAMERAS)}."
        )
    if len(set(names)) != len(names):
        raise ValueError(f"Duplicate camera names in {list(names)}.")
    return names
