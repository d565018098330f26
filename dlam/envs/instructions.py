"""One plain-English instruction per MetaWorld MT50 task (the ``language_instruction`` entry)."""

from __future__ import annotations

from dlam.envs.metaworld_tasks import canonical_task

__all__ = ["METAWORLD_INSTRUCTIONS", "metaworld_instruction"]

#: Instruction of each MT50 task, keyed by the bare task name (see :data:`MT50_TASKS`).
METAWORLD_INSTRUCTIONS: dict[str, str] = {
    "assembly": "Pick up the nut and place it onto the peg.",
    "basketball": "Pick up the basketball and dunk it into the hoop.",
    "bin-picking": "Pick up the puck from one bin and place it into the other bin.",
    "box-close": "Pick up the lid and place it on the box to close it.",
    "button-press-topdown": "Press the button from the top.",
    "button-press-topdown-wall": "Press the button behind the wall from the top.",
    "button-press": "Press the button from the front.",
    "button-press-wall": "Press the button behind the wall from the front.",
    "coffee-button": "Press the button on the coffee machine.",
    "coffee-pull": "Pull the mug out from under the coffee machine.",
    "coffee-push": "Push the mug under the coffee machine.",
    "dial-turn": "Rotate the dial 180 degrees.",
    "disassemble": "Pick the nut off the peg.",
    "door-close": "Close the door.",
    "door-lock": "Lock the door by turning the lock downwards.",
    "door-open": "Open the door.",
    "door-unlock": "Unlock the door by turning the lock.",
    "hand-insert": "Insert the gripper into the hole.",
    "drawer-close": "Push the drawer closed.",
    "drawer-open": "Pull the drawer open.",
    "faucet-open": "Rotate the faucet handle counter-clockwise to open it.",
    "faucet-close": "Rotate the faucet handle clockwise to close it.",
    "hammer": "Pick up the hammer and hammer the nail into the wall.",
    "handle-press-side": "Press the handle down from the side.",
    "handle-press": "Press the handle down.",
    "handle-pull-side": "Pull the handle up from the side.",
    "handle-pull": "Pull the handle up.",
    "lever-pull": "Pull the lever up.",
    "pick-place-wall": "Pick up the puck, reach over the wall and place the puck at the goal.",
    "pick-out-of-hole": "Pick the peg out of the hole.",
    "pick-place": "Pick up the puck and place it at the goal.",
    "plate-slide": "Slide the plate into the cabinet.",
    "plate-slide-side": "Slide the plate into the cabinet from the side.",
    "plate-slide-back": "Slide the plate out of the cabinet.",
    "plate-slide-back-side": "Slide the plate out of the cabinet from the side.",
    "peg-insert-side": "Insert the peg into the hole from the side.",
    "peg-unplug-side": "Unplug the peg from the side.",
    "soccer": "Kick the soccer ball into the goal.",
    "stick-push": "Grasp the stick and push the box with it.",
    "stick-pull": "Grasp the stick and pull the box with it.",
    "push": "Push the puck to the goal.",
    "push-wall": "Push the puck around the wall to the goal.",
    "push-back": "Pull the puck back to the goal.",
    "reach": "Reach the goal position.",
    "reach-wall": "Reach the goal position behind the wall.",
    "shelf-place": "Pick up the puck and place it onto the shelf.",
    "sweep-into": "Sweep the puck into the hole.",
    "sweep": "Sweep the puck off the table.",
    "window-open": "Push the window open.",
    "window-close": "Push the window closed.",
}


def metaworld_instruction(task: str) -> str:
    """Returns the instruction of an MT50 task (name with or without ``-v3``).

    Raises:
        ValueError: if the task is unknown; the message lists the valid names.
    """
    return METAWORLD_INSTRUCTIONS[canonical_task(task)]
