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
flow velocity (:mod:`dlam.modules.flow.ode`); :meth:`FlowMatchingActor.forward` integrates it
with Euler steps from noise and writes the chunks, reusing the conditioning's keys and values
across the steps (:mod:`dlam.modules.flow.inference`). Only the action chunk is executed
(:func:`~dlam.modules.chunk_executor`).

Units: with ``normalization="mean_std"`` the network works on normalised values — the state is
normalised inside :meth:`FlowMatchingActor.condition`, training targets pass through
:meth:`FlowMatchingActor.normalize_targets`, and generated chunks are unnormalised before they are
returned (then clamped to ``action_clip``), so every key below is in the data's units. The
statistics are buffers of :attr:`FlowMatchingActor.normalizer` (in the weights file).

Keys (batch ``[B]``; an unbatched input is accepted and answered unbatched), the defaults of
:class:`FlowMatchingActor._AcceptedKeys` (change them with :meth:`FlowMatchingActor.set_keys`)::

    in:  ("observation", "image", <view>)   uint8 [B, 3, H, W]   every view
         language_instruction               str / NonTensorStack of B str
         ("observation", "state")           float [B, S]          when state_dim is set
    out: ("vla_action", "chunk")            float [B, H, A]
         ("vla_action", "latent", <view>)   float [B, H, K, d]    every latent view
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey
from torch import nn

from dlam.keys import ACTION_CHUNK_KEY, IMAGE_KEY, INSTRUCTION_KEY, STATE_KEY
from dlam.modules.flow.config import FlowActorConfig
from dlam.modules.flow.inference import (
    KeyValueCache,
    cached_chunk_pass,
    compile_for_inference,
    condition_cache,
)
from dlam.modules.flow.instructions import InstructionEmbedding, instruction_list
from dlam.modules.flow.ode import euler_integrate
from dlam.modules.image_encoder import make_image_encoder
from dlam.modules.normalization import (
    ACTION_FEATURE,
    STATE_FEATURE,
    Normalizer,
    latent_feature,
)
from dlam.modules.transformer import Transformer

__all__ = ["FlowMatchingActor", "block_causal_mask", "time_embedding"]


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


def _view_key(keys: NestedKey | Mapping[str, NestedKey], view: str) -> NestedKey:
    """``keys[view]`` for a per-view mapping, else ``(*keys, view)`` under the root ``keys``."""
    if isinstance(keys, Mapping):
        return keys[view]
    return (*keys, view) if isinstance(keys, tuple) else (keys, view)


def time_embedding(tau: torch.Tensor, width: int) -> torch.Tensor:
    """Sinusoidal embedding of ``τ [B]`` in [0, 1] → ``[B, width]`` (periods 4e-3 … 4)."""
    half = width // 2
    freqs = torch.exp(torch.linspace(math.log(1.0), math.log(1000.0), half, device=tau.device))
    angles = tau.float()[:, None] * freqs[None] * (2 * math.pi / 4)
    emb = torch.cat([angles.sin(), angles.cos()], dim=-1)
    return nn.functional.pad(emb, (0, width - 2 * half))


class FlowMatchingActor(TensorDictModuleBase):
    """The flow-matching policy as a TensorDict module (see the module docstring for its keys;
    :meth:`set_keys` renames them, as :class:`torchrl.modules.vla.VLAWrapperBase` does).

    Args:
        config (FlowActorConfig): sizes and choices.

    Attributes:
        latent_views: the views with a generated latent stream (empty: action-only).
        normalizer: the :class:`~dlam.modules.Normalizer` of ``action``, ``state`` and
            ``latent/<view>`` (mode ``config.normalization``; fill it with
            :meth:`~dlam.modules.Normalizer.set_stats` before training).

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
        >>> actor.set_keys(image={"corner2": "pixels"}, action_chunk="action_chunk").in_keys
        ['pixels', 'language_instruction']
    """

    @dataclass
    class _AcceptedKeys:
        """Configurable keys (``set_keys(name=None)`` restores a default).

        Attributes:
            image (NestedKey or mapping of view to NestedKey): the frames ``uint8 [B, 3, H, W]``
                of every view: a root, view ``v`` read from ``(*image, v)``, or one key per view
                (``{view: key}``, naming every view). Defaults to ``("observation", "image")``.
            state (NestedKey): the state ``float [B, S]`` (read when ``state_dim`` is set).
                Defaults to ``("observation", "state")``.
            instruction (NestedKey): the instruction (str / NonTensorStack of B str). Defaults to
                ``"language_instruction"``.
            action_chunk (NestedKey): the generated action chunk ``float [B, H, A]``. Defaults
                to ``("vla_action", "chunk")``.
            generated_latent (NestedKey or mapping of view to NestedKey): the generated
                latent-mean chunk ``float [B, H, K, d]`` of every latent view: a root (view
                ``v`` written to ``(*generated_latent, v)``) or one key per latent view.
                Defaults to ``("vla_action", "latent")``.
        """

        image: NestedKey | Mapping[str, NestedKey] = IMAGE_KEY
        state: NestedKey = STATE_KEY
        instruction: NestedKey = INSTRUCTION_KEY
        action_chunk: NestedKey = ACTION_CHUNK_KEY
        # the root of dlam.keys.generated_latent_key
        generated_latent: NestedKey | Mapping[str, NestedKey] = (ACTION_CHUNK_KEY[0], "latent")

    default_keys = _AcceptedKeys

    def __init__(self, config: FlowActorConfig) -> None:
        super().__init__()
        self.config = config
        cfg = config
        self.latent_views = cfg.latent_views
        self._tensor_keys = self._AcceptedKeys()
        self._update_keys()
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
        self.normalizer = Normalizer(self.feature_shapes, mode=cfg.normalization)

    # -- keys ---------------------------------------------------------------------------------

    @property
    def tensor_keys(self) -> _AcceptedKeys:
        """The keys in use (:class:`_AcceptedKeys`)."""
        return self._tensor_keys

    def set_keys(self, **kwargs: NestedKey | Mapping[str, NestedKey] | None) -> FlowMatchingActor:
        """Rename keys: each keyword is a field of :class:`_AcceptedKeys`; ``None`` restores
        its default. ``in_keys`` and ``out_keys`` follow.

        Returns:
            ``self``.

        Raises:
            ValueError: an unknown name (the message lists the accepted ones), or a per-view
                mapping that misses or adds views (``image``: the config's ``views``;
                ``generated_latent``: its ``latent_views``).
        """
        accepted = [f.name for f in fields(self._AcceptedKeys)]
        defaults = self._AcceptedKeys()
        for name, value in kwargs.items():
            if name not in accepted:
                raise ValueError(f"{name!r} is not an accepted key; accepted keys are {accepted}")
            if value is None:
                value = getattr(defaults, name)
            views = {"image": self.config.views, "generated_latent": self.latent_views}.get(name)
            if isinstance(value, Mapping):
                if views is None:
                    raise ValueError(f"{name!r} takes one key, got the mapping {dict(value)}")
                missing = [v for v in views if v not in value]
                extra = sorted(set(value) - set(views))
                if missing or extra:
                    raise ValueError(
                        f"{name!r} maps views {sorted(value)}; expected {list(views)} "
                        f"(missing {missing}, unknown {extra})"
                    )
                value = dict(value)
            setattr(self._tensor_keys, name, value)
        self._update_keys()
        return self

    def image_key(self, view: str) -> NestedKey:
        """Where the frames of ``view`` are read."""
        return _view_key(self._tensor_keys.image, view)

    def generated_latent_key(self, view: str) -> NestedKey:
        """Where the generated latent chunk of latent view ``view`` is written."""
        return _view_key(self._tensor_keys.generated_latent, view)

    def _update_keys(self) -> None:
        keys = self._tensor_keys
        self.in_keys = [*(self.image_key(v) for v in self.config.views), keys.instruction] + (
            [keys.state] if self.config.state_dim else []
        )
        self.out_keys = [
            keys.action_chunk,
            *(self.generated_latent_key(v) for v in self.latent_views),
        ]

    @property
    def feature_shapes(self) -> dict[str, tuple[int, ...]]:
        """``{feature: shape}`` of what the normalizer covers: ``action`` ``(A,)``, ``state``
        ``(S,)`` when the state is used, ``latent/<view>`` ``(K, d)`` per latent view."""
        cfg = self.config
        shapes: dict[str, tuple[int, ...]] = {ACTION_FEATURE: (cfg.action_dim,)}
        if cfg.state_dim:
            shapes[STATE_FEATURE] = (cfg.state_dim,)
        for view in cfg.latent_views:
            shapes[latent_feature(view)] = (cfg.num_latents, cfg.latent_dim)
        return shapes

    def normalize_targets(
        self, action: torch.Tensor, latents: Mapping[str, torch.Tensor]
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """Training targets in the network's units: ``(action [B, H, A], {view: [B, H, K, d]})``
        normalised per dimension (unchanged with ``normalization="none"``)."""
        norm = self.normalizer
        return norm.normalize(ACTION_FEATURE, action), {
            v: norm.normalize(latent_feature(v), z) for v, z in latents.items()
        }

    # -- conditioning -------------------------------------------------------------------------

    @property
    def num_condition_tokens(self) -> int:
        image = sum(enc.num_tokens for enc in self.image_encoders.values())
        return image + 1 + (1 if self.state_proj is not None else 0)

    def condition(self, tensordict: TensorDictBase) -> torch.Tensor:
        """Conditioning tokens ``[B, Nc, width]`` of a batched tensordict ``[B]``."""
        tokens = []
        keys = self._tensor_keys
        for i, (view, encoder) in enumerate(self.image_encoders.items()):
            key = self.image_key(view)
            frames = tensordict.get(key, default=None)
            if frames is None:
                raise KeyError(f"FlowMatchingActor needs the image of view {view!r} at {key!r}")
            if frames.ndim != 4 or frames.shape[-2:] != (self.config.image_size,) * 2:
                raise ValueError(
                    f"{key!r} has shape {tuple(frames.shape)}; expected "
                    f"[B, 3, {self.config.image_size}, {self.config.image_size}]"
                )
            tokens.append(encoder(frames) + self.view_embed[i])
        batch = tokens[0].shape[0]
        value = tensordict.get(keys.instruction, default=None)
        if value is None:
            raise KeyError(f"FlowMatchingActor needs {keys.instruction!r}")
        tokens.append(self.instruction(instruction_list(value, batch)))
        if self.state_proj is not None:
            state = tensordict.get(keys.state, default=None)
            if state is None or state.shape[-1] != self.config.state_dim:
                got = None if state is None else tuple(state.shape)
                raise ValueError(f"{keys.state!r} must be [B, {self.config.state_dim}]; got {got}")
            state = self.normalizer.normalize(STATE_FEATURE, state.float())
            tokens.append(self.state_proj(state).unsqueeze(1))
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
        time = self.time_mlp(time_embedding(tau, cfg.width))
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
        (:meth:`velocity_cached`; :func:`~dlam.modules.flow.inference.condition_cache`).
        """
        return condition_cache(self.transformer, condition)

    def velocity_cached(
        self,
        cache: KeyValueCache,
        action: torch.Tensor,
        latents: Mapping[str, torch.Tensor],
        tau: torch.Tensor,
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """:meth:`velocity` with the conditioning read from :meth:`condition_cache`; only the
        chunk tokens pass through the blocks (same result, fewer tokens)."""
        x = self._embed_chunk(action, latents, tau)
        num_condition = cache[0][0].shape[2]
        mask = self._mask(num_condition, x.device)[num_condition:]
        return self._read_chunk(cached_chunk_pass(self.transformer, cache, x, mask))

    # -- generation ---------------------------------------------------------------------------

    def compile_for_inference(self) -> FlowMatchingActor:
        """Compile chunk generation (:func:`~dlam.modules.flow.inference.compile_for_inference`:
        the image encoders and :meth:`denoise` of this instance, with inductor's weight
        freezing). An evaluation switch: load the checkpoint first.

        Returns:
            ``self``.
        """
        return compile_for_inference(self)

    def generate(
        self,
        tensordict: TensorDictBase,
        *,
        num_steps: int | None = None,
        generator: torch.Generator | None = None,
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """Euler-integrate both streams from noise (τ = 1) to data (τ = 0).

        Returns:
            ``(action chunk [B, H, A], {view: latent chunk [B, H, K, d]})``, float32, in the
            data's units (unnormalised); the actions are then clamped to ``action_clip``.
        """
        cfg = self.config
        condition = self.condition(tensordict)
        batch, device = condition.shape[0], condition.device
        noise = torch.randn(
            batch, cfg.horizon, sum(self._stream_sizes), device=device, generator=generator
        )
        chunk = self.denoise(condition, noise, num_steps or cfg.num_steps)
        action, latents = self._unpack(chunk)
        action = self.normalizer.unnormalize(ACTION_FEATURE, action)
        latents = {v: self.normalizer.unnormalize(latent_feature(v), z) for v, z in latents.items()}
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
        cache: KeyValueCache,
        noise: torch.Tensor,
        num_steps: int,
    ) -> torch.Tensor:
        """Euler-integrate the flat chunk ``[B, H, Σ]`` from ``noise`` (τ = 1) to τ = 0 with the
        velocity of :meth:`velocity_cached`."""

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
        tensordict.set(self._tensor_keys.action_chunk, action)
        for view, z in latents.items():
            tensordict.set(self.generated_latent_key(view), z)
        return tensordict
