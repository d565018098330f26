"""Executing an actor's action chunk one action per env step."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey

from dlam.keys import ACTION_CHUNK_KEY

__all__ = ["ChunkExecutor", "chunk_executor"]


class ChunkExecutor(TensorDictModuleBase):
    """Executes the action chunk of an actor one action per env step, re-planning every
    ``replan_every`` steps or at a reset (``is_init`` True, from
    :class:`~torchrl.envs.InitTracker`).

    TorchRL's :class:`~torchrl.modules.tensordict_module.actors.MultiStepActorWrapper` does the
    same for batched envs but expands an unbatched env's action to ``[1, A]``; this small queue
    keeps the env's own batch shape. The queue lives in the module (one env at a time).

    Keys::

        in:  the actor's in_keys, is_init   bool [*B, 1]
        out: the actor's out_keys (("vla_action", "chunk") float [*B, H, A] rewritten from the
             queue between re-plans), action float [*B, A]

    Args:
        actor: writes ``("vla_action", "chunk")`` ``[*B, H, A]``.

    Keyword Args:
        replan_every: executed actions between actor calls, in ``[1, H]``.
        action_key: where the executed action goes. Defaults to ``"action"``.
        init_key: the reset flag ``[*B, 1]``. Defaults to ``"is_init"``.

    Raises:
        ValueError: ``replan_every`` below 1, or (forward) above the chunk length.
        KeyError: (forward) a tensordict without ``init_key``: a new episode could not be told
            from the next step of the last one, whose queued chunk would be executed.
    """

    def __init__(
        self,
        actor: TensorDictModuleBase,
        *,
        replan_every: int,
        action_key: NestedKey = "action",
        init_key: NestedKey = "is_init",
    ) -> None:
        super().__init__()
        if replan_every < 1:
            raise ValueError(f"replan_every must be >= 1, got {replan_every}")
        self.actor = actor
        self.replan_every = replan_every
        self.action_key, self.init_key = action_key, init_key
        self.in_keys = [*actor.in_keys, init_key]
        self.out_keys = [*actor.out_keys, action_key]
        self._chunk: torch.Tensor | None = None
        self._used = 0

    def reset(self) -> None:
        """Forget the queued chunk (the next call re-plans)."""
        self._chunk, self._used = None, 0

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        is_init = tensordict.get(self.init_key, default=None)
        if is_init is None:
            raise KeyError(
                f"ChunkExecutor needs the reset flag {self.init_key!r} to tell a new episode "
                "from the next step of the last one (whose queued chunk it would execute); "
                "append torchrl.envs.InitTracker() to the env"
            )
        restart = bool(is_init.any())
        if self._chunk is None or restart or self._used >= self.replan_every:
            self._chunk = self.actor(tensordict).get(ACTION_CHUNK_KEY)
            if self._chunk.shape[-2] < self.replan_every:
                raise ValueError(
                    f"replan_every={self.replan_every} exceeds the chunk length "
                    f"{self._chunk.shape[-2]}"
                )
            self._used = 0
        else:
            tensordict.set(ACTION_CHUNK_KEY, self._chunk)
        tensordict.set(self.action_key, self._chunk[..., self._used, :])
        self._used += 1
        return tensordict


def chunk_executor(
    actor: TensorDictModuleBase,
    *,
    horizon: int,
    replan_every: int,
    action_key: NestedKey = "action",
) -> ChunkExecutor:
    """A :class:`ChunkExecutor`: only the action chunk is executed, re-planning every
    ``replan_every`` steps. The env needs an :class:`~torchrl.envs.InitTracker`.

    Raises:
        ValueError: ``replan_every`` outside ``[1, horizon]``.
    """
    if not 1 <= replan_every <= horizon:
        raise ValueError(f"replan_every={replan_every} must be in [1, horizon={horizon}]")
    return ChunkExecutor(actor, replan_every=replan_every, action_key=action_key)
