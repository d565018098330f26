"""The flow-matching actor: jointly generates the action chunk and per-view latent-mean chunks.

Conditioning (computed once per chunk): the current frame of every view (a pluggable image
encoder, :mod:`dlam.modules.image_encoder`), the language instruction (a learned embedding table
over the instructions seen in training) and, optionally, the proprioceptive state.

Generated chunk, per step ``h < H`` (interleaved in this order)::

    [latent token(s) of view 1, ..., latent token(s) of view M, action token]

each view's latent ``[K, d]`` is either one token (``latent_tokens="flat"``: ``K·d`` projected to
the width) or ``K`` tokens (``"per_latent"``). Attention is block-causal over steps (a step attends
to itself, to earlier steps and to all conditioning tokens) or full; conditioning tokens attend
to conditioning tokens only, so they do not depend on the noisy chunk. The network predicts the
flow velocity (:mod:`dlam.objectives.flow_matching`); :meth:`FlowMatchingActor.forward`
integrates it with Euler steps from noise and writes the chunks. Only the action chunk is
executed (:func:`chunk_executor`).

Keys (batch ``[B]``; an unbatched input is accepted and answered unbatched)::

    in:  ("observation", "image", <view>)   uint8 [B, 3, H, W]   every view
         language_instruction               str / NonTensorStack of B str
         ("observation", "state")           float [B, S]          when state_dim is set
    out: ("vla_action", "chunk")            float [B, H, A]
         ("vla_action", "latent", <view>)   float [B, H, K, d]    every latent view
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey
from torch import nn

from dlam.keys import ACTION_CHUNK_KEY, INSTRUCTION_KEY, STATE_KEY, image_key
from dlam.modules.image_encoder import IMAGE_ENCODERS, make_image_encoder
from dlam.modules.transformer import Transformer

__all__ = [
    "ATTENTION_MODES",
    "LATENT_TOKEN_MODES",
    "FlowActorConfig",
    "FlowMatchingActor",
    "InstructionEmbedding",
    "ChunkExecutor",
    "block_causal_mask",
    "chunk_executor",
    "generated_latent_key",
]

#: Valid ``attention`` values.
ATTENTION_MODES: tuple[str, ...] = ("block_causal", "full")
#: Valid ``latent_tokens`` values.
LATENT_TOKEN_MODES: tuple[str, ...] = ("flat", "per_latent")


def generated_latent_key(view: str) -> tuple[str, str, str]:
    """``("vla_action", "latent", view)``: the generated latent-mean chunk ``[.., H, K, d]``."""
    return (ACTION_CHUNK_KEY[0], "latent", view)


def block_causal_mask(
    num_condition: int,
    tokens_per_step: int,
    horizon: int,
    *,
    causal: bool = True,
    device: torch.device | str = "cpu",
) -> torch.Tensor:
    """Attention mask of ``[condition tokens, step 0 tokens, ..., step H−1 tokens]``.

    Args:
        num_condition: conditioning tokens (first in the sequence).
        tokens_per_step: tokens of one chunk step.
        horizon: chunk steps H.

    Keyword Args:
        causal: block-causal over steps (True) or full attention among chunk tokens (False).
        device: where to build the mask.

    Returns:
        bool ``[N, N]`` (True = attend), ``N = num_condition + tokens_per_step * horizon``.
        Conditioning tokens attend to conditioning tokens only; chunk tokens attend to every
        conditioning token and to the chunk tokens of their own and (causal) earlier steps or
        (full) all steps.
    """
    n = num_condition + tokens_per_step * horizon
    step = torch.full((n,), -1, dtype=torch.long, device=device)
    step[num_condition:] = torch.arange(horizon, device=device).repeat_interleave(tokens_per_step)
    query, key = step[:, None], step[None, :]
    is_cond_key = key < 0
    if causal:
        chunk = key <= query
    else:
        chunk = torch.ones(n, n, dtype=torch.bool, device=device)
    return torch.where(query < 0, is_cond_key, is_cond_key | (chunk & (key >= 0)))


class InstructionEmbedding(nn.Module):
    """A learned embedding per known instruction string.

    Args:
        instructions: the instructions seen in training (order fixes the table rows).
        width: embedding width.

    Raises (forward):
        KeyError: an instruction outside the table (the message lists a few known ones).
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


@dataclass
class FlowActorConfig:
    """Everything that rebuilds a :class:`FlowMatchingActor` (stored in policy checkpoints).

    Attributes:
        action_dim: A.
        horizon: chunk length H.
        views: camera views conditioned on (current frame of each).
        image_size: square frame side of every view.
        instructions: the instruction vocabulary.
        latent_views: views whose latent means are generated (empty: action-only).
        num_latents, latent_dim: K and d of the latent targets.
        state_dim: S, or ``None`` to ignore the state.
        width, depth, num_heads, mlp_ratio: the Transformer.
        image_encoder: ``"cnn"`` or ``"patch"``.
        patch_size: patch side of ``"patch"``.
        latent_tokens: ``"flat"`` or ``"per_latent"``.
        attention: ``"block_causal"`` or ``"full"``.
        num_steps: Euler steps at inference.
        action_clip: generated actions are clamped to ``[-action_clip, action_clip]``
            (``None``: no clamp).
    """

    action_dim: int
    horizon: int
    views: tuple[str, ...]
    image_size: int
    instructions: tuple[str, ...]
    latent_views: tuple[str, ...] = ()
    num_latents: int = 0
    latent_dim: int = 0
    state_dim: int | None = None
    width: int = 128
    depth: int = 4
    num_heads: int = 4
    mlp_ratio: float = 4.0
    image_encoder: str = "cnn"
    patch_size: int = 16
    latent_tokens: str = "flat"
    attention: str = "block_causal"
    num_steps: int = 10
    action_clip: float | None = 1.0

    def __post_init__(self) -> None:
        self.views = tuple(self.views)
        self.latent_views = tuple(self.latent_views)
        self.instructions = tuple(self.instructions)
        if not self.views:
            raise ValueError("FlowActorConfig.views is empty; the actor needs at least one view")
        unknown = [v for v in self.latent_views if v not in self.views]
        if unknown:
            raise ValueError(f"latent_views {unknown} are not among views {list(self.views)}")
        if self.latent_views and (self.num_latents < 1 or self.latent_dim < 1):
            raise ValueError(
                f"latent streams need num_latents and latent_dim >= 1, got K={self.num_latents}, "
                f"d={self.latent_dim}"
            )
        for name, value, choices in (
            ("attention", self.attention, ATTENTION_MODES),
            ("latent_tokens", self.latent_tokens, LATENT_TOKEN_MODES),
            ("image_encoder", self.image_encoder, IMAGE_ENCODERS),
        ):
            if value not in choices:
                raise ValueError(f"{name}={value!r}; expected one of {choices}")
        if self.horizon < 1 or self.action_dim < 1:
            raise ValueError(
                f"horizon={self.horizon} and action_dim={self.action_dim} must be >= 1"
            )

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable fields."""
        out = asdict(self)
        for name in ("views", "latent_views", "instructions"):
            out[name] = list(out[name])
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> FlowActorConfig:
        """Inverse of :meth:`to_dict`."""
        return cls(**dict(data))


def _time_embedding(tau: torch.Tensor, width: int) -> torch.Tensor:
    """Sinusoidal embedding of ``τ [B]`` in [0, 1] → ``[B, width]`` (periods 4e-3 … 4)."""
    half = width // 2
    freqs = torch.exp(torch.linspace(math.log(1.0), math.log(1000.0), half, device=tau.device))
    angles = tau.float()[:, None] * freqs[None] * (2 * math.pi / 4)
    emb = torch.cat([angles.sin(), angles.cos()], dim=-1)
    return nn.functional.pad(emb, (0, width - 2 * half))


def _compiled_frozen(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``torch.compile(fn)`` with inductor's ``freezing`` and ``cpp_wrapper`` on whenever it
    (re)compiles.

    Freezing folds the weights into the graph as constants and pre-packs them for oneDNN; the
    C++ wrapper launches the graph's kernels from C++ instead of Python, whose per-kernel cost
    is most of a batch-1 chunk's time (a few hundred small GEMMs). Both are read from the
    inductor config when a call compiles (``torch.compile``'s ``options`` do not switch
    freezing on), hence the patch around every call.
    """
    from torch._inductor import config as inductor_config

    compiled = torch.compile(fn, dynamic=False)

    @functools.wraps(fn)
    def call(*args: Any, **kwargs: Any) -> Any:
        with inductor_config.patch(freezing=True, cpp_wrapper=True):
            return compiled(*args, **kwargs)

    return call


def _heads(attn: nn.Module, x: torch.Tensor) -> tuple[torch.Tensor, ...]:
    """q, k, v ``[B, heads, N, head_dim]`` of an :class:`~dlam.modules.Attention` on ``x``."""
    batch, length, _ = x.shape
    qkv = attn.qkv(x).view(batch, length, 3, attn.num_heads, attn.head_dim)
    return qkv.permute(2, 0, 3, 1, 4).unbind(0)


def _instruction_list(value: Any, batch: int) -> list[str]:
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


class FlowMatchingActor(TensorDictModuleBase):
    """The flow-matching policy as a TensorDict module (see the module docstring for its keys).

    Args:
        config (FlowActorConfig): sizes and choices.

    Attributes:
        latent_views: the views with a generated latent stream (empty: action-only).

    Examples:
        >>> cfg = FlowActorConfig(action_dim=4, horizon=5, views=("corner2",), image_size=32,
        ...                       instructions=("reach the goal",), latent_views=("corner2",),
        ...                       num_latents=2, latent_dim=8, width=32, depth=1, num_heads=2)
        >>> actor = FlowMatchingActor(cfg)
        >>> td = TensorDict({("observation", "image", "corner2"):
        ...                  torch.zeros(3, 3, 32, 32, dtype=torch.uint8)}, [3])
        >>> td.set_non_tensor("language_instruction", "reach the goal")  # doctest: +SKIP
        >>> actor(td)["vla_action", "chunk"].shape  # doctest: +SKIP
        torch.Size([3, 5, 4])
    """

    def __init__(self, config: FlowActorConfig) -> None:
        super().__init__()
        self.config = config
        cfg = config
        self.latent_views = cfg.latent_views
        self.in_keys = [*(image_key(v) for v in cfg.views), INSTRUCTION_KEY] + (
            [STATE_KEY] if cfg.state_dim else []
        )
        self.out_keys = [ACTION_CHUNK_KEY, *(generated_latent_key(v) for v in cfg.latent_views)]
        width = cfg.width
        self.image_encoders = nn.ModuleDict(
            {
                v: make_image_encoder(
                    cfg.image_encoder,
                    image_size=cfg.image_size,
                    width=width,
                    patch_size=cfg.patch_size,
                )
                for v in cfg.views
            }
        )
        self.view_embed = nn.Parameter(torch.zeros(len(cfg.views), width))
        self.instruction = InstructionEmbedding(cfg.instructions, width)
        self.state_proj = nn.Linear(cfg.state_dim, width) if cfg.state_dim else None
        # chunk tokens
        self.per_latent = cfg.latent_tokens == "per_latent"
        latent_in = cfg.latent_dim if self.per_latent else cfg.num_latents * cfg.latent_dim
        self.latent_slots = (cfg.num_latents if self.per_latent else 1) if cfg.latent_views else 0
        self.tokens_per_step = len(cfg.latent_views) * self.latent_slots + 1
        self.action_in = nn.Linear(cfg.action_dim, width)
        self.action_out = nn.Linear(width, cfg.action_dim)
        self.latent_in = nn.ModuleDict({v: nn.Linear(latent_in, width) for v in cfg.latent_views})
        self.latent_out = nn.ModuleDict({v: nn.Linear(width, latent_in) for v in cfg.latent_views})
        self.slot_embed = nn.Parameter(torch.randn(self.tokens_per_step, width) * 0.02)
        self.step_embed = nn.Parameter(torch.randn(cfg.horizon, width) * 0.02)
        self.time_mlp = nn.Sequential(nn.Linear(width, width), nn.SiLU(), nn.Linear(width, width))
        self.transformer = Transformer(width, cfg.depth, cfg.num_heads, mlp_ratio=cfg.mlp_ratio)

    # -- conditioning -------------------------------------------------------------------------

    @property
    def num_condition_tokens(self) -> int:
        image = sum(enc.num_tokens for enc in self.image_encoders.values())
        return image + 1 + (1 if self.state_proj is not None else 0)

    def condition(self, tensordict: TensorDictBase) -> torch.Tensor:
        """Conditioning tokens ``[B, Nc, width]`` of a batched tensordict ``[B]``."""
        tokens = []
        for i, (view, encoder) in enumerate(self.image_encoders.items()):
            frames = tensordict.get(image_key(view), default=None)
            if frames is None:
                raise KeyError(
                    f"FlowMatchingActor needs the image of view {view!r} at {image_key(view)!r}"
                )
            if frames.ndim != 4 or frames.shape[-2:] != (self.config.image_size,) * 2:
                raise ValueError(
                    f"{image_key(view)!r} has shape {tuple(frames.shape)}; expected "
                    f"[B, 3, {self.config.image_size}, {self.config.image_size}]"
                )
            tokens.append(encoder(frames) + self.view_embed[i])
        batch = tokens[0].shape[0]
        value = tensordict.get(INSTRUCTION_KEY, default=None)
        if value is None:
            raise KeyError(f"FlowMatchingActor needs {INSTRUCTION_KEY!r}")
        tokens.append(self.instruction(_instruction_list(value, batch)))
        if self.state_proj is not None:
            state = tensordict.get(STATE_KEY, default=None)
            if state is None or state.shape[-1] != self.config.state_dim:
                got = None if state is None else tuple(state.shape)
                raise ValueError(f"{STATE_KEY!r} must be [B, {self.config.state_dim}]; got {got}")
            tokens.append(self.state_proj(state.float()).unsqueeze(1))
        dtype = tokens[0].dtype
        return torch.cat([t.to(dtype) for t in tokens], dim=1)

    # -- velocity -----------------------------------------------------------------------------

    def _check_chunk(self, name: str, x: torch.Tensor, tail: tuple[int, ...]) -> None:
        expected = (self.config.horizon, *tail)
        if x.ndim != len(expected) + 1 or tuple(x.shape[1:]) != expected:
            raise ValueError(
                f"noisy {name} chunk has shape {tuple(x.shape)}; expected "
                f"[B, {', '.join(map(str, expected))}]"
            )

    def _embed_chunk(
        self, action: torch.Tensor, latents: Mapping[str, torch.Tensor], tau: torch.Tensor
    ) -> torch.Tensor:
        """Noisy chunk → tokens ``[B, H * tokens_per_step, width]`` (step-major, interleaved)."""
        cfg = self.config
        self._check_chunk("action", action, (cfg.action_dim,))
        step_tokens = []
        for view in cfg.latent_views:
            if view not in latents:
                raise KeyError(f"velocity() needs the noisy latent chunk of view {view!r}")
            z = latents[view]
            self._check_chunk(f"latent {view!r}", z, (cfg.num_latents, cfg.latent_dim))
            z = z if self.per_latent else z.flatten(2).unsqueeze(2)  # [B, H, slots, ·]
            step_tokens.append(self.latent_in[view](z.float()))
        step_tokens.append(self.action_in(action.float()).unsqueeze(2))
        x = torch.cat(step_tokens, dim=2)  # [B, H, tokens_per_step, width]
        time = self.time_mlp(_time_embedding(tau, cfg.width))
        x = x + self.slot_embed + self.step_embed[:, None] + time[:, None, None].to(x.dtype)
        return x.flatten(1, 2)

    def _read_chunk(self, out: torch.Tensor) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """Chunk-token outputs ``[B, H * tokens_per_step, width]`` → velocities."""
        cfg = self.config
        batch = out.shape[0]
        out = out.view(batch, cfg.horizon, self.tokens_per_step, cfg.width)
        v_action = self.action_out(out[:, :, -1]).float()
        v_latents = {}
        for i, view in enumerate(cfg.latent_views):
            slots = out[:, :, i * self.latent_slots : (i + 1) * self.latent_slots]
            v = self.latent_out[view](slots).float()
            v_latents[view] = v.reshape(batch, cfg.horizon, cfg.num_latents, cfg.latent_dim)
        return v_action, v_latents

    def _mask(self, num_condition: int, device: torch.device) -> torch.Tensor:
        return block_causal_mask(
            num_condition,
            self.tokens_per_step,
            self.config.horizon,
            causal=self.config.attention == "block_causal",
            device=device,
        )

    def velocity(
        self,
        condition: torch.Tensor,
        action: torch.Tensor,
        latents: Mapping[str, torch.Tensor],
        tau: torch.Tensor,
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """Predicted flow velocities (one pass over conditioning and chunk tokens).

        Args:
            condition: ``[B, Nc, width]`` from :meth:`condition`.
            action: noisy action chunk ``[B, H, A]``.
            latents: per latent view, the noisy latent chunk ``[B, H, K, d]``.
            tau: flow time ``[B]``.

        Returns:
            ``(v_action [B, H, A], {view: v_latent [B, H, K, d]})``, float32.
        """
        x = self._embed_chunk(action, latents, tau)
        x = torch.cat([condition.to(x.dtype), x], dim=1)
        out = self.transformer(x, self._mask(condition.shape[1], x.device))
        return self._read_chunk(out[:, condition.shape[1] :])

    def condition_cache(self, condition: torch.Tensor) -> list[tuple[torch.Tensor, torch.Tensor]]:
        """Per block, the keys and values of the conditioning tokens ``[B, heads, Nc, hd]``.

        Conditioning tokens attend to conditioning tokens only, so their hidden states do not
        depend on the noisy chunk: computed once, they serve every Euler step
        (:meth:`velocity_cached`).
        """
        cache, h = [], condition
        for block in self.transformer.blocks:
            _, k, v = _heads(block.attn, block.norm1(h))
            cache.append((k, v))
            h = block(h)
        return cache

    def velocity_cached(
        self,
        cache: Sequence[tuple[torch.Tensor, torch.Tensor]],
        action: torch.Tensor,
        latents: Mapping[str, torch.Tensor],
        tau: torch.Tensor,
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """:meth:`velocity` with the conditioning read from :meth:`condition_cache`; only the
        chunk tokens pass through the blocks (same result, fewer tokens)."""
        x = self._embed_chunk(action, latents, tau)
        num_condition = cache[0][0].shape[2]
        mask = self._mask(num_condition, x.device)[num_condition:]
        batch, length, width = x.shape
        for block, (k_cond, v_cond) in zip(self.transformer.blocks, cache, strict=True):
            attn = block.attn
            q, k, v = _heads(attn, block.norm1(x))
            k = torch.cat([k_cond.to(k.dtype), k], dim=2)
            v = torch.cat([v_cond.to(v.dtype), v], dim=2)
            scores = ((q * attn.head_dim**-0.5) @ k.transpose(-2, -1)).masked_fill(
                ~mask, float("-inf")
            )
            out = (scores.softmax(dim=-1) @ v).transpose(1, 2).reshape(batch, length, width)
            x = x + attn.proj(out)
            x = x + block.mlp(block.norm2(x))
        return self._read_chunk(self.transformer.norm(x))

    # -- generation ---------------------------------------------------------------------------

    def compile_for_inference(self) -> FlowMatchingActor:
        """Compile chunk generation with ``torch.compile`` and inductor's weight freezing.

        The image encoders and :meth:`denoise` (where the time goes: the conditioning's keys
        and values, then every Euler step, unrolled into one graph) of this instance are
        replaced by compiled versions whose weights are folded in as constants and whose
        kernels are launched from C++, which removes the per-op overhead that dominates at
        batch 1. An evaluation switch: weights changed afterwards are not seen, so load the
        checkpoint first. Each new input shape or autocast state compiles once
        (one to two minutes on a CPU: the Euler loop is unrolled); outputs match the eager ones
        within float tolerance.

        Returns:
            ``self``.
        """
        for encoder in self.image_encoders.values():
            encoder.forward = _compiled_frozen(encoder.forward)
        self.denoise = _compiled_frozen(self.denoise)
        return self

    def generate(
        self,
        tensordict: TensorDictBase,
        *,
        num_steps: int | None = None,
        generator: torch.Generator | None = None,
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """Euler-integrate both streams from noise (τ = 1) to data (τ = 0).

        Returns:
            ``(action chunk [B, H, A], {view: latent chunk [B, H, K, d]})``, float32; the
            actions are clamped to ``action_clip``.
        """
        cfg = self.config
        condition = self.condition(tensordict)
        batch, device = condition.shape[0], condition.device
        noise = torch.randn(
            batch, cfg.horizon, sum(self._stream_sizes), device=device, generator=generator
        )
        chunk = self.denoise(condition, noise, num_steps or cfg.num_steps)
        action, latents = self._unpack(chunk)
        if cfg.action_clip is not None:
            action = action.clamp(-cfg.action_clip, cfg.action_clip)
        return action, latents

    @property
    def _stream_sizes(self) -> list[int]:
        """Widths of the action and every latent stream in the flat chunk ``[B, H, Σ]``."""
        cfg = self.config
        return [cfg.action_dim] + [cfg.num_latents * cfg.latent_dim] * len(cfg.latent_views)

    def _unpack(self, x: torch.Tensor) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """Flat chunk ``[B, H, Σ]`` → ``(action [B, H, A], {view: latent [B, H, K, d]})``."""
        cfg = self.config
        parts = x.split(self._stream_sizes, dim=-1)
        latents = {
            v: p.reshape(*x.shape[:2], cfg.num_latents, cfg.latent_dim)
            for v, p in zip(cfg.latent_views, parts[1:], strict=True)
        }
        return parts[0], latents

    def denoise(self, condition: torch.Tensor, noise: torch.Tensor, num_steps: int) -> torch.Tensor:
        """The flat chunk ``[B, H, Σ]`` generated from ``noise`` given the conditioning tokens
        ``[B, Nc, width]``: :meth:`condition_cache`, then :meth:`integrate` (the part
        :meth:`compile_for_inference` compiles, one graph per ``num_steps``)."""
        return self.integrate(self.condition_cache(condition), noise, num_steps)

    def integrate(
        self,
        cache: Sequence[tuple[torch.Tensor, torch.Tensor]],
        noise: torch.Tensor,
        num_steps: int,
    ) -> torch.Tensor:
        """Euler-integrate the flat chunk ``[B, H, Σ]`` from ``noise`` (τ = 1) to τ = 0 with the
        velocity of :meth:`velocity_cached`."""
        from dlam.objectives.flow_matching import euler_integrate

        def velocity(x: torch.Tensor, tau: torch.Tensor) -> torch.Tensor:
            v_action, v_latents = self.velocity_cached(cache, *self._unpack(x), tau)
            flat = [v_action] + [v_latents[v].flatten(2) for v in self.config.latent_views]
            return torch.cat(flat, dim=-1)

        return euler_integrate(velocity, noise, num_steps)

    @torch.no_grad()
    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        unbatched = tensordict.batch_dims == 0
        source = tensordict.unsqueeze(0) if unbatched else tensordict
        if source.batch_dims != 1:
            raise ValueError(
                f"FlowMatchingActor takes a batch [B] or an unbatched tensordict; got batch "
                f"size {tuple(tensordict.batch_size)}"
            )
        action, latents = self.generate(source)
        if unbatched:
            action, latents = action[0], {v: z[0] for v, z in latents.items()}
        tensordict.set(ACTION_CHUNK_KEY, action)
        for view, z in latents.items():
            tensordict.set(generated_latent_key(view), z)
        return tensordict


class ChunkExecutor(TensorDictModuleBase):
    """Executes the action chunk of an actor one action per env step, re-planning every
    ``replan_every`` steps or at a reset (``is_init`` True, from
    :class:`~torchrl.envs.InitTracker`).

    TorchRL's :class:`~torchrl.modules.tensordict_module.actors.MultiStepActorWrapper` does the
    same for batched envs but expands an unbatched env's action to ``[1, A]``; this small queue
    keeps the env's own batch shape. The queue lives in the module (one env at a time).

    Args:
        actor: writes ``("vla_action", "chunk")`` ``[*B, H, A]``.

    Keyword Args:
        replan_every: executed actions between actor calls, in ``[1, H]``.
        action_key: where the executed action goes. Defaults to ``"action"``.
        init_key: the reset flag ``[*B, 1]``. Defaults to ``"is_init"``.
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
        restart = is_init is not None and bool(is_init.any())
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
