"""The instruction table of the flow-matching actor: one learned embedding per known
instruction, read from ``language_instruction``."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import torch
from torch import nn

from dlam.keys import INSTRUCTION_KEY

__all__ = ["InstructionEmbedding", "instruction_list"]


class InstructionEmbedding(nn.Module):
    """A learned embedding per known instruction string.

    Args:
        instructions: the instructions seen in training (order fixes the table rows).
        width: embedding width.

    Raises:
        ValueError: no instructions, or a duplicate one.
        KeyError (forward): an instruction outside the table (the message lists a few known
            ones).
    """

    def __init__(self, instructions: Sequence[str], width: int) -> None:
        super().__init__()
        if not instructions:
            raise ValueError("InstructionEmbedding needs at least one instruction")
        self.instructions = tuple(instructions)
        self.index = {text: i for i, text in enumerate(self.instructions)}
        if len(self.index) != len(self.instructions):
            raise ValueError("InstructionEmbedding got duplicate instructions")
        self.table = nn.Embedding(len(self.instructions), width)

    def forward(self, texts: Sequence[str]) -> torch.Tensor:
        """``texts`` (B strings) → ``[B, 1, width]``."""
        try:
            ids = [self.index[t] for t in texts]
        except KeyError as err:
            known = list(self.instructions[:5]) + (["..."] if len(self.instructions) > 5 else [])
            raise KeyError(
                f"unknown language instruction {err.args[0]!r}: the policy knows "
                f"{len(self.instructions)} instructions from its training data, e.g. {known}"
            ) from None
        return self.table(torch.tensor(ids, device=self.table.weight.device)).unsqueeze(1)


def instruction_list(value: Any, batch: int) -> list[str]:
    """The ``batch`` instruction strings of a ``language_instruction`` entry.

    Args:
        value: one string (repeated ``batch`` times), a ``NonTensorStack`` / non-tensor data of
            ``batch`` strings, or a sequence of ``batch`` strings.
        batch: B.

    Raises:
        ValueError: anything else (the message shows the value).
    """
    if hasattr(value, "tolist"):
        value = value.tolist()
    if hasattr(value, "data") and not isinstance(value, list):
        value = value.data
    if isinstance(value, str):
        return [value] * batch
    texts = list(value)
    if len(texts) != batch or not all(isinstance(t, str) for t in texts):
        raise ValueError(
            f"{INSTRUCTION_KEY!r} must hold one string per example (batch {batch}); got {value!r}"
        )
    return texts
