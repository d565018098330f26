"""The pick-and-place task of a LIBERO env as the scripted expert needs it: the goal predicate
(:func:`pick_place_goal`) and the boxes of the bodies involved (:func:`pick_place_scene`).

The task comes from the BDDL goal of the env's parsed problem (one ``(On obj target)`` or
``(In obj target_region)`` predicate); the shapes of the bodies (boxes in their own frames) are
read once from the simulator when the expert is built.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import torch

__all__ = ["PickPlaceGoal", "PickPlaceScene", "body_box", "pick_place_goal", "pick_place_scene"]


@dataclass(frozen=True)
class PickPlaceGoal:
    """What a pick-and-place task asks, from its BDDL goal.

    Attributes:
        relation: ``"on"`` or ``"in"`` (the goal predicate).
        object_name: the object to move (a BDDL object name, e.g. ``"akita_black_bowl_1"``).
        target_name: where it goes: an object (``"plate_1"``) or a region site
            (``"basket_1_contain_region"``).
        target_body: the body whose top the object is placed on or dropped from: the target
            itself, or the region's parent object.
        target_is_region: whether ``target_name`` is a region site.
    """

    relation: Literal["on", "in"]
    object_name: str
    target_name: str
    target_body: str
    target_is_region: bool


def pick_place_goal(parsed_problem: Mapping[str, Any]) -> PickPlaceGoal:
    """Reads the object and the target of a pick-and-place task from its parsed BDDL problem.

    Args:
        parsed_problem: LIBERO's parsed problem (``LiberoTaskEnv.parsed_problem``), with
            ``goal_state`` (a list of predicates such as ``["on", "bowl_1", "plate_1"]``) and
            ``regions`` (region name -> ``{"target": parent, ...}``).

    Returns:
        The :class:`PickPlaceGoal`.

    Raises:
        ValueError: unless the goal is exactly one ``on`` or ``in`` predicate.
    """
    goal = [list(predicate) for predicate in parsed_problem["goal_state"]]
    if len(goal) != 1 or len(goal[0]) != 3 or goal[0][0].lower() not in ("on", "in"):
        raise ValueError(
            f"A pick-and-place goal is one (On obj target) or (In obj region) predicate; got "
            f"{goal}."
        )
    relation, obj, target = goal[0][0].lower(), goal[0][1], goal[0][2]
    regions = parsed_problem.get("regions", {})
    is_region = target in regions
    body = regions[target]["target"] if is_region else target
    return PickPlaceGoal(relation, obj, target, body, is_region)


def body_box(robosuite_env: Any, name: str) -> tuple[torch.Tensor, torch.Tensor]:
    """The box around an object's or fixture's collision geoms, in its root body's frame.

    Args:
        robosuite_env: a LIBERO robosuite env (``LiberoTaskEnv.robosuite_env``).
        name: a BDDL object or fixture name.

    Returns:
        ``(center, half_size)``, ``float32 [3]`` each, in the root body's frame (the frame of
        its ``("observation", "object_pose", name)``).
    """
    sim = robosuite_env.sim
    model, data = sim.model._model, sim.data._data
    root = robosuite_env.obj_body_id[name]
    body_pos, body_mat = data.xpos[root], data.xmat[root].reshape(3, 3)
    low, high = np.full(3, np.inf), np.full(3, -np.inf)
    for geom in range(model.ngeom):
        if model.geom_contype[geom] == 0 and model.geom_conaffinity[geom] == 0:
            continue  # visual only
        body = int(model.geom_bodyid[geom])
        while body not in (0, root):
            body = int(model.body_parentid[body])
        if body != root:
            continue
        rotation = body_mat.T @ data.geom_xmat[geom].reshape(3, 3)
        center = (
            body_mat.T @ (data.geom_xpos[geom] - body_pos) + rotation @ model.geom_aabb[geom, :3]
        )
        extent = np.abs(rotation) @ model.geom_aabb[geom, 3:]
        low, high = np.minimum(low, center - extent), np.maximum(high, center + extent)
    if not np.isfinite(low).all():
        raise ValueError(f"{name!r} has no collision geoms.")
    return (
        torch.tensor((low + high) / 2, dtype=torch.float32),
        torch.tensor((high - low) / 2, dtype=torch.float32),
    )


@dataclass(frozen=True)
class PickPlaceScene:
    """A task's goal with the shapes the expert needs (see :func:`pick_place_scene`).

    Attributes:
        goal: the :class:`PickPlaceGoal`.
        boxes: body name -> ``(center [3], half_size [3])`` in the body's frame, for the
            object, the target body and every other object and fixture (the obstacles).
        region_half_size: ``float32 [3]`` half size of the target region site (``In``
            goals), else ``None``.
        robot_base: ``float32 [3]`` world position of the robot's base (rim grasps face it).
    """

    goal: PickPlaceGoal
    boxes: Mapping[str, tuple[torch.Tensor, torch.Tensor]]
    region_half_size: torch.Tensor | None
    robot_base: torch.Tensor


def pick_place_scene(env: Any) -> PickPlaceScene:
    """Reads the goal and the shapes of a :class:`~dlam.envs.libero.LiberoTaskEnv`'s task.

    Args:
        env: the env (any camera set; ``privileged=True`` is what the expert then reads).

    Returns:
        The :class:`PickPlaceScene`.

    Raises:
        ValueError: if the task is not a single on / in goal.
    """
    goal = pick_place_goal(env.parsed_problem)
    robosuite_env = env.robosuite_env
    names = [*robosuite_env.objects_dict, *robosuite_env.fixtures_dict]
    boxes = {name: body_box(robosuite_env, name) for name in names}
    region = None
    if goal.target_is_region:
        size = robosuite_env.object_sites_dict[goal.target_name].size
        region = torch.tensor(np.asarray(size, dtype=np.float64)[:3], dtype=torch.float32)
    robot = robosuite_env.robots[0]
    base = robosuite_env.sim.data.get_body_xpos(robot.robot_model.root_body)
    return PickPlaceScene(goal, boxes, region, torch.tensor(base, dtype=torch.float32))
