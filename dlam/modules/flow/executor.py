"""Executing an actor's action chunk one action per env step, with one queue per env."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey

from dlam.keys import ACTION_CHUNK_KEY

__all__ = ["ChunkExecutor", "chunk_executor"]


class ChunkExecutor(TensorDictModuleBase):
    """Executes the action chunk of an actor one action per env step. Every env of a batch has
    its own queue: env ``i`` re-plans after ``replan_every`` of its own steps or at its own reset
    (``is_init[i]`` True, from :class:`~torchrl.envs.InitTracker`); the other envs keep executing
    their queued chunks.

    At a step where only some envs re-plan, the actor is called on the sub-batch of those envs
    (``tensordict[mask]``) and its outputs are scattered into their queues; when every env
    re-plans (always the case for an unbatched env) it is called on the tensordict itself.

    TorchRL's :class:`~torchrl.modules.tensordict_module.actors.MultiStepActorWrapper` also
    re-plans per env, but keeps its cache and step counter in the tensordict (they must survive
    every ``step_mdp``) and expands an unbatched env's action to ``[1, A]``; this queue lives in
    the module and keeps the env's own batch shape, so one executor serves one env (batched or
    not) at a time: :meth:`reset` it, or start with every env's ``is_init`` True, to switch.

    Keys::

        in:  the actor's in_keys, is_init   bool [*B, 1]
        out: the actor's out_keys, every step (between re-plans rewritten from the queue:
             ("vla_action", "chunk") float [*B, H, A] and the actor's other outputs, e.g. the
             generated latent chunks), action float [*B, A]

    Args:
        actor: writes ``chunk_key`` ``[*B, H, A]`` (and possibly other out_keys with batch
            ``[*B]``).

    Keyword Args:
        replan_every: executed actions between actor calls, in ``[1, H]``.
        action_key: where the executed action goes. Defaults to ``"action"``.
        init_key: the reset flag ``[*B, 1]``. Defaults to ``"is_init"``.
        chunk_key: the actor's action chunk ``[*B, H, A]``. Defaults to the actor's
            ``tensor_keys.action_chunk`` when it has one (:meth:`FlowMatchingActor.set_keys
            <dlam.modules.FlowMatchingActor.set_keys>`), else ``("vla_action", "chunk")``.

    Raises:
        ValueError: ``replan_every`` below 1, or (forward) above the chunk length, or (forward) a
            batch shape other than the queue's while some env is not at a reset.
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
        chunk_key: NestedKey | None = None,
    ) -> None:
        super().__init__()
        if replan_every < 1:
            raise ValueError(f"replan_every must be >= 1, got {replan_every}")
        self.actor = actor
        self.replan_every = replan_every
        if chunk_key is None:
            actor_keys = getattr(actor, "tensor_keys", None)
            chunk_key = getattr(actor_keys, "action_chunk", ACTION_CHUNK_KEY)
        self.action_key, self.init_key, self.chunk_key = action_key, init_key, chunk_key
        self.in_keys = [*actor.in_keys, init_key]
        self.out_keys = [*actor.out_keys, action_key]
        self._queue: TensorDictBase | None = None
        self._used: torch.Tensor | None = None

    def reset(self) -> None:
        """Forget every queued chunk (the next call re-plans every env)."""
        self._queue, self._used = None, None

    def _replan_mask(self, tensordict: TensorDictBase) -> torch.Tensor:
        """bool ``[*B]``: the envs that re-plan at this step."""
        is_init = tensordict.get(self.init_key, default=None)
        if is_init is None:
            raise KeyError(
                f"ChunkExecutor needs the reset flag {self.init_key!r} to tell a new episode "
                "from the next step of the last one (whose queued chunk it would execute); "
                "append torchrl.envs.InitTracker() to the env"
            )
        is_init = is_init.reshape(tensordict.batch_size)
        if self._queue is None or self._queue.batch_size != tensordict.batch_size:
            if self._queue is not None and not bool(is_init.all()):
                raise ValueError(
                    f"ChunkExecutor queues chunks of batch {tuple(self._queue.batch_size)}; got "
                    f"batch {tuple(tensordict.batch_size)} with some env not at a reset "
                    "(reset() the executor before switching envs)"
                )
            return torch.ones_like(is_init)
        return is_init | (self._used >= self.replan_every)

    def _plan(self, tensordict: TensorDictBase) -> TensorDictBase:
        """The actor's outputs on ``tensordict``, after checking the chunk length."""
        output = self.actor(tensordict)
        horizon = output.get(self.chunk_key).shape[-2]
        if horizon < self.replan_every:
            raise ValueError(f"replan_every={self.replan_every} exceeds the chunk length {horizon}")
        return output.select(*self.actor.out_keys, strict=False)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        replan = self._replan_mask(tensordict)
        if bool(replan.all()):
            # the actor writes its outputs into ``tensordict`` itself
            self._queue = self._plan(tensordict)
            self._used = torch.zeros_like(replan, dtype=torch.long)
        else:
            if bool(replan.any()):
                # out of place: earlier steps' tensordicts hold the old queue's tensors
                queue = self._queue.clone()
                queue[replan] = self._plan(tensordict[replan])
                self._queue = queue
                self._used = self._used.masked_fill(replan, 0)
            tensordict.update(self._queue)
        chunk = self._queue.get(self.chunk_key)
        index = self._used.to(chunk.device)[..., None, None].expand(
            *chunk.shape[:-2], 1, chunk.shape[-1]
        )
        tensordict.set(self.action_key, chunk.gather(-2, index).squeeze(-2))
        self._used = self._used + 1
        return tensordict


def chunk_executor(
    actor: TensorDictModuleBase,
    *,
    horizon: int,
    replan_every: int,
    action_key: NestedKey = "action",
) -> ChunkExecutor:
    """A :class:`ChunkExecutor`: only the action chunk is executed, re-planning every
    ``replan_every`` steps of each env and at its resets. The env needs an
    :class:`~torchrl.envs.InitTracker`.

    Raises:
        ValueError: ``replan_every`` outside ``[1, horizon]``.
    """
    if not 1 <= replan_every <= horizon:
        raise ValueError(f"replan_every={replan_every} must be in [1, horizon={horizon}]")
    return ChunkExecutor(actor, replan_every=replan_every, action_key=action_key)
