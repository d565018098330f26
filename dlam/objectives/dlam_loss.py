"""The full pretraining objective: encode, decode and the weighted component losses."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase, TensorDictParams, TensorDictSequential, dispatch
from tensordict.utils import NestedKey
from torch import nn
from torchrl.objectives import LossModule

from dlam.keys import (
    FORWARD_PAIRS,
    PAIRS,
    PIXELS_KEY,
    code_key,
    loc_key,
    log_var_key,
    recon_key,
    vq_loss_key,
)
from dlam.modules.decoder import SourceConditionedDecoder
from dlam.modules.encoder import TransitionEncoder
from dlam.modules.quantizer import VectorQuantizer
from dlam.modules.triplet import TripletDecoder, TripletEncoder
from dlam.objectives.common import TripletPosteriorKeys, check_reduction, get_checked
from dlam.objectives.composition import CompositionLoss
from dlam.objectives.prior import PriorLoss
from dlam.objectives.reconstruction import ReconstructionLoss
from dlam.objectives.reversal import ReversalLoss
from dlam.variants import VariantSpec, get_variant

__all__ = ["DLAMLoss"]


class _LossParams(TensorDictParams):
    """The loss's TensorDictParams, compared with itself as a plain object.

    Weak-key containers, such as the one :class:`torch.utils.module_tracker.ModuleTracker`
    (under :class:`~torch.utils.flop_counter.FlopCounterMode`) fills with every submodule,
    compare a module with itself; TensorDictParams' element-wise ``==`` answers with a
    TensorDict there, whose truth value raises. ``params == params`` is ``True`` here; any
    other comparison stays element-wise.
    """

    def __eq__(self, other: object) -> bool | TensorDictBase:
        return True if other is self else super().__eq__(other)

    def __ne__(self, other: object) -> bool | TensorDictBase:
        return False if other is self else super().__ne__(other)

    __hash__ = TensorDictParams.__hash__


def _transition_encoder(module: nn.Module) -> TransitionEncoder | None:
    """dlam's own encoder behind ``module`` (itself or a :class:`TripletEncoder`'s), if any."""
    if isinstance(module, TripletEncoder):
        return module.encoder
    return module if isinstance(module, TransitionEncoder) else None


def _decoder_network(module: nn.Module) -> SourceConditionedDecoder | None:
    """dlam's own decoder behind ``module`` (itself or a :class:`TripletDecoder`'s), if any."""
    if isinstance(module, TripletDecoder):
        return module.decoder
    return module if isinstance(module, SourceConditionedDecoder) else None


class DLAMLoss(LossModule):
    """``λ_rec L_rec + λ_prior L_prior + λ_comp L_comp + λ_rev L_rev`` for one of the six variants.

    Takes a triplet batch, encodes the pairs ab, bc, ac (and ba when reversal is on), decodes the
    three forward pairs from their means, and runs the component losses of the variant. Each
    ``loss_*`` entry is already weighted, so their sum is the objective.

    The encoder and decoder are registered with
    :meth:`~torchrl.objectives.LossModule.convert_to_functional`: their parameters are
    ``loss.encoder_params`` / ``loss.decoder_params`` (TensorDictParams, the modules' own
    parameters), the forward pass runs the networks under them, and with ``delay_encoder`` /
    ``delay_decoder`` a detached copy ``loss.target_encoder_params`` /
    ``loss.target_decoder_params`` is created that :class:`~torchrl.objectives.SoftUpdate` or
    :class:`~torchrl.objectives.HardUpdate` keeps as a target (EMA) network;
    :meth:`encode` runs the encoder under either set. The networks also stay ordinary
    submodules named ``encoder`` and ``decoder``, so checkpoints keep their parameter names.

    The encoder/decoder contract (``K`` latent tokens of width ``d``; ``*B`` any batch shape; keys
    as configured with :meth:`set_keys`, defaults from :mod:`dlam.keys`):

    - **encoder**, a :class:`~tensordict.nn.TensorDictModuleBase`: reads ``pixels``
      ``[*B, 3, C, H, W]`` (uint8 or float in [0, 1]; frames a, b, c) and writes, for every pair
      ``p`` of :attr:`pairs` (ab, bc, ac, plus ba for variants with reversal), ``loc_p`` and
      ``log_var_p`` float ``[*B, K, d]`` (the clipped ℓ; zeros for point embeddings and the
      fixed-σ head). A quantizing encoder also writes ``code_p`` int64 ``[*B, K]`` and
      ``vq_loss_p`` ``[*B]`` for the forward pairs (``loss_vq`` is then added; ``perplexity`` too
      when the module has a ``num_codes`` attribute).
    - **decoder**, a :class:`~tensordict.nn.TensorDictModuleBase`: reads ``pixels`` and
      ``loc_p`` of the forward pairs and writes ``recon_p`` ``[*B, C, H, W]`` (the target frame
      of ``p`` predicted from its source frame and mean).

    dlam's own :class:`~dlam.modules.TransitionEncoder` and
    :class:`~dlam.modules.SourceConditionedDecoder` (what :func:`~dlam.modules.build_model`
    returns) are accepted as they are and wrapped in :class:`~dlam.modules.TripletEncoder` /
    :class:`~dlam.modules.TripletDecoder`, whose keys follow :meth:`set_keys`; the head mode and
    the ``K, d`` of such networks are checked against the variant. A user's module must itself
    read and write the configured keys. The loss flattens ``*B`` before the networks run.

    Args:
        encoder (TensorDictModuleBase or TransitionEncoder): F_φ (see the contract above).
        decoder (TensorDictModuleBase or SourceConditionedDecoder): D_ω.

    Keyword Args:
        variant (str): one of :data:`dlam.variants.VARIANTS`. Defaults to ``"dlam"``.
        rec_coef, prior_coef, comp_coef, rev_coef (float): λ_rec, λ_prior, λ_comp, λ_rev
            (paper: 1, 0.005, 0.05, 0.05).
        lambda_log_var (float): λ_ℓ. Defaults to 0.1.
        free_nats (float): KL floor. Defaults to 1.
        free_nats_mode (str): ``"total"`` (paper) or ``"per_token"``. Defaults to ``"total"``.
        rho_max (float): ρ_max. Defaults to 0.9.
        vq_coef (float): weight of the VQ loss when the encoder quantizes. Defaults to 1.
        relation_warmup_steps (int): a departure from the paper, off (0) by default: the
            composition and reversal weights ramp linearly from 0 to their value over the first
            N training-mode calls, so that z = 0 (which satisfies both relations exactly) is not
            the first minimum the encoder reaches. The count is the non-persistent buffer
            ``train_calls`` (a trainer that resumes sets it to the resumed step).
        prior_warmup_steps (int): a departure from the paper, off (0) by default: the prior
            weight ramps the same way (KL annealing), so that the prior does not shrink the
            means to nothing before the decoder has learned to read them (posterior collapse).
        rec_change_weight, rec_change_threshold (float): see :class:`ReconstructionLoss`
            (``change_weight``, ``change_threshold``; a departure, off by default).
        scale_invariant_relations (bool): a departure, off by default: the composition and
            reversal losses measure their mean error relative to the size of the means
            (:func:`~dlam.objectives.common.scale_invariant_discrepancy`), so that shrinking
            the latent towards 0 does not satisfy them.
        reduction (str): ``"mean"`` (the default: the paper's averages), ``"sum"`` (the sum of
            the per-example values, B × the mean) or ``"none"`` (each ``loss_*`` is ``[*B]``,
            per example; refused with ``scale_invariant_relations``, whose relation terms are
            batch-level ratios). Diagnostics stay batch means.
        delay_encoder, delay_decoder (bool): create the target parameters of the encoder /
            decoder (for a :class:`~torchrl.objectives.SoftUpdate`). Defaults to ``False``.

    Keys:
        - in: ``pixels`` ``[*B, 3, C, H, W]`` (plus any other key the modules read).
        - out: ``loss_rec``, ``rec_mse``; per variant ``loss_prior``, ``kl``, ``loss_comp``,
          ``comp_discrepancy``, ``loss_rev``, ``rev_discrepancy``, ``loss_vq``,
          ``perplexity``; ``rho``; diagnostics ``sigma_mean`` and ``loc_abs_mean`` (scalars;
          ``loss_*`` are ``[*B]`` with ``reduction="none"``). :attr:`out_keys` lists them in the
          order the keyword call ``loss(pixels=...)`` returns them.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from dlam.modules import ModelConfig, build_model
        >>> cfg = ModelConfig(image_size=16, patch_size=8, width=32, encoder_depth=1,
        ...                   decoder_depth=1, num_heads=2, num_latents=2, latent_dim=4)
        >>> loss = DLAMLoss(*build_model(cfg, "dlam"), variant="dlam")
        >>> batch = TensorDict({"pixels": torch.rand(2, 3, 3, 16, 16)}, [2])
        >>> out = loss(batch)
        >>> sorted(k for k in out.keys() if k.startswith("loss_"))
        ['loss_comp', 'loss_prior', 'loss_rec', 'loss_rev']
        >>> values = loss(pixels=torch.rand(2, 3, 3, 16, 16))  # a tuple, in loss.out_keys order
        >>> loss.out_keys[0], values[0].shape
        ('loss_rec', torch.Size([]))
    """

    @dataclass
    class _AcceptedKeys(TripletPosteriorKeys):
        """Configurable keys (``*B`` the batch shape).

        Attributes:
            loc_ab, log_var_ab, loc_bc, log_var_bc, loc_ac, log_var_ac, loc_ba, log_var_ba
                (NestedKey): the posteriors ``[*B, K, d]`` the encoder writes. Default to
                ``("latent", <pair>, "loc" | "log_var")``.
            pixels (NestedKey): triplet frames ``[*B, 3, C, H, W]``. Defaults to ``"pixels"``.
            recon_ab, recon_bc, recon_ac (NestedKey): reconstructions ``[*B, C, H, W]`` the
                decoder writes. Default to ``("recon", <pair>)``.
            code_ab, code_bc, code_ac, code_ba (NestedKey): VQ codes ``[*B, K]`` (quantizing
                encoders). Default to ``("latent", <pair>, "code")``.
            vq_loss_ab, vq_loss_bc, vq_loss_ac, vq_loss_ba (NestedKey): VQ losses ``[*B]``.
                Default to ``("latent", <pair>, "vq_loss")``.
        """

        loc_ba: NestedKey = loc_key("ba")
        log_var_ba: NestedKey = log_var_key("ba")
        pixels: NestedKey = PIXELS_KEY
        recon_ab: NestedKey = recon_key("ab")
        recon_bc: NestedKey = recon_key("bc")
        recon_ac: NestedKey = recon_key("ac")
        code_ab: NestedKey = code_key("ab")
        code_bc: NestedKey = code_key("bc")
        code_ac: NestedKey = code_key("ac")
        code_ba: NestedKey = code_key("ba")
        vq_loss_ab: NestedKey = vq_loss_key("ab")
        vq_loss_bc: NestedKey = vq_loss_key("bc")
        vq_loss_ac: NestedKey = vq_loss_key("ac")
        vq_loss_ba: NestedKey = vq_loss_key("ba")

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys

    encoder: nn.Module
    encoder_params: TensorDictParams
    target_encoder_params: TensorDictParams
    decoder: nn.Module
    decoder_params: TensorDictParams
    target_decoder_params: TensorDictParams

    def __init__(
        self,
        encoder: TensorDictModuleBase | TransitionEncoder,
        decoder: TensorDictModuleBase | SourceConditionedDecoder,
        *,
        variant: str | VariantSpec = "dlam",
        rec_coef: float = 1.0,
        prior_coef: float = 0.005,
        comp_coef: float = 0.05,
        rev_coef: float = 0.05,
        lambda_log_var: float = 0.1,
        free_nats: float = 1.0,
        free_nats_mode: str = "total",
        rho_max: float = 0.9,
        vq_coef: float = 1.0,
        relation_warmup_steps: int = 0,
        prior_warmup_steps: int = 0,
        rec_change_weight: float = 0.0,
        rec_change_threshold: float = 0.05,
        scale_invariant_relations: bool = False,
        reduction: str = "mean",
        delay_encoder: bool = False,
        delay_decoder: bool = False,
    ) -> None:
        super().__init__()
        spec = get_variant(variant)
        for name, module, plain in (
            ("encoder", encoder, TransitionEncoder),
            ("decoder", decoder, SourceConditionedDecoder),
        ):
            if not isinstance(module, (TensorDictModuleBase, plain)):
                raise TypeError(
                    f"DLAMLoss {name} must be a TensorDictModuleBase (reading and writing the "
                    f"keys of the DLAMLoss docstring) or a dlam {plain.__name__}; got "
                    f"{type(module).__name__}"
                )
        network = _transition_encoder(encoder)
        decoder_network = _decoder_network(decoder)
        if network is not None and network.head.mode != spec.head:
            raise ValueError(
                f"variant {spec.name!r} needs a {spec.head!r} head; the encoder has "
                f"{network.head.mode!r} (build it with build_encoder(cfg, {spec.name!r}))"
            )
        if network is not None and decoder_network is not None:
            encoded = (network.num_latents, network.latent_dim)
            decoded = (decoder_network.num_latents, decoder_network.latent_dim)
            if encoded != decoded:
                raise ValueError(
                    f"encoder writes [K={encoded[0]}, d={encoded[1]}] tokens; decoder "
                    f"reads [K={decoded[0]}, d={decoded[1]}]"
                )
        self.variant = spec
        self.reduction = check_reduction(reduction, "DLAMLoss")
        self.vq_coef = vq_coef
        self.pairs = PAIRS if spec.reversal else FORWARD_PAIRS
        # Ordinary submodules first (the checkpoint names and the parameter order of before),
        # then the functional registration: encoder_params / decoder_params hold the same
        # parameters, target_*_params a detached copy when delayed.
        self.encoder = encoder
        self.decoder = decoder
        self.convert_to_functional(encoder, "encoder", create_target_params=delay_encoder)
        self.convert_to_functional(decoder, "decoder", create_target_params=delay_decoder)
        for name in ("encoder", "decoder"):
            for params in (f"{name}_params", f"target_{name}_params"):
                if params in self._modules:
                    self._modules[params].__class__ = _LossParams
        self._wraps_encoder = isinstance(encoder, TransitionEncoder)
        self._wraps_decoder = isinstance(decoder, SourceConditionedDecoder)
        self.triplet_encoder = (
            TripletEncoder(encoder, pairs=self.pairs) if self._wraps_encoder else encoder
        )
        self.triplet_decoder = TripletDecoder(decoder) if self._wraps_decoder else decoder
        self.model = TensorDictSequential(self.triplet_encoder, self.triplet_decoder)
        if network is not None:
            self.quantized = network.quantizer is not None
            self.num_codes = network.quantizer.num_codes if self.quantized else None
        else:
            self.quantized = all(vq_loss_key(p) in encoder.out_keys for p in FORWARD_PAIRS)
            self.num_codes = getattr(encoder, "num_codes", None)
        for name, steps in (
            ("relation_warmup_steps", relation_warmup_steps),
            ("prior_warmup_steps", prior_warmup_steps),
        ):
            if steps < 0:
                raise ValueError(f"{name} must be >= 0, got {steps}")
        self.relation_warmup_steps = relation_warmup_steps
        self.prior_warmup_steps = prior_warmup_steps
        self.register_buffer("train_calls", torch.zeros((), dtype=torch.long), persistent=False)
        self.reconstruction = ReconstructionLoss(
            coef=rec_coef,
            change_weight=rec_change_weight,
            change_threshold=rec_change_threshold,
            reduction=reduction,
        )
        self.prior = (
            PriorLoss(
                free_nats=free_nats,
                free_nats_mode=free_nats_mode,
                coef=prior_coef,
                reduction=reduction,
            )
            if spec.prior
            else None
        )
        self.composition = (
            CompositionLoss(
                lambda_log_var=lambda_log_var if spec.head == "gaussian" else 0.0,
                rho_max=rho_max,
                learn_rho=spec.learn_rho,
                operator=spec.composition,
                coef=comp_coef,
                scale_invariant=scale_invariant_relations,
                reduction=reduction,
            )
            if spec.composition is not None
            else None
        )
        self.reversal = (
            ReversalLoss(
                lambda_log_var=lambda_log_var if spec.head == "gaussian" else 0.0,
                coef=rev_coef,
                scale_invariant=scale_invariant_relations,
                reduction=reduction,
            )
            if spec.reversal
            else None
        )

    def _forward_value_estimator_keys(self, **kwargs) -> None:
        pass

    def _apply(
        self, fn: Callable[[torch.Tensor], torch.Tensor], *args: Any, **kwargs: Any
    ) -> DLAMLoss:
        """``.to()``/``.float()``/...: afterwards ``encoder_params`` / ``decoder_params`` hold the
        networks' converted buffers again (a conversion replaces buffers, not parameters, so the
        functional copies would otherwise drift from the submodules a checkpoint saves)."""
        out = super()._apply(fn, *args, **kwargs)
        for name in ("encoder", "decoder"):
            params = self.__dict__.get("_modules", {}).get(f"{name}_params")
            module = self.__dict__.get(name)
            if params is None or module is None:
                continue
            for key, buffer in module.named_buffers():
                params.set(tuple(key.split(".")), buffer)
        return out

    def set_keys(self, **kwargs) -> None:
        """Rename keys (the fields of ``DLAMLoss._AcceptedKeys``; ``None`` restores a default).

        The component losses and dlam's own triplet wrappers follow; a user's encoder or
        decoder module must read and write the new keys itself.
        """
        super().set_keys(**kwargs)
        keys = self.tensor_keys
        forward_posteriors = {
            f"{kind}_{p}": getattr(keys, f"{kind}_{p}")
            for p in FORWARD_PAIRS
            for kind in ("loc", "log_var")
        }
        self.reconstruction.set_keys(
            pixels=keys.pixels, **{f"recon_{p}": getattr(keys, f"recon_{p}") for p in FORWARD_PAIRS}
        )
        for component in (self.prior, self.composition):
            if component is not None:
                component.set_keys(**forward_posteriors)
        if self.reversal is not None:
            self.reversal.set_keys(
                loc_ab=keys.loc_ab,
                log_var_ab=keys.log_var_ab,
                loc_ba=keys.loc_ba,
                log_var_ba=keys.log_var_ba,
            )
        if self._wraps_encoder:
            out_keys = []
            for pair in self.pairs:
                out_keys += [getattr(keys, f"loc_{pair}"), getattr(keys, f"log_var_{pair}")]
                if self.quantized:
                    out_keys += [getattr(keys, f"code_{pair}"), getattr(keys, f"vq_loss_{pair}")]
            self.triplet_encoder.in_keys = [keys.pixels]
            self.triplet_encoder.out_keys = out_keys
        if self._wraps_decoder:
            pairs = self.triplet_decoder.pairs
            self.triplet_decoder.in_keys = [
                keys.pixels,
                *(getattr(keys, f"loc_{p}") for p in pairs),
            ]
            self.triplet_decoder.out_keys = [getattr(keys, f"recon_{p}") for p in pairs]
        self.model = TensorDictSequential(self.triplet_encoder, self.triplet_decoder)

    @property
    def in_keys(self) -> list[NestedKey]:
        """The keys read from the input: ``pixels`` and whatever else the modules read."""
        keys = [self.tensor_keys.pixels]
        return keys + [k for k in self.model.in_keys if k not in keys]

    @property
    def out_keys(self) -> list[str]:
        """The entries of the output, in the order a keyword call returns them."""
        keys = ["loss_rec", "rec_mse"]
        if self.prior is not None:
            keys += ["loss_prior", "kl"]
        if self.composition is not None:
            keys += ["loss_comp", "comp_discrepancy"]
        keys.append("rho")
        if self.reversal is not None:
            keys += ["loss_rev", "rev_discrepancy"]
        if self.relation_warmup_steps:
            keys.append("relation_scale")
        if self.prior_warmup_steps and self.prior is not None:
            keys.append("prior_scale")
        if self.quantized:
            keys.append("loss_vq")
            if self.num_codes is not None:
                keys.append("perplexity")
        return keys + ["sigma_mean", "loc_abs_mean"]

    @property
    def rho(self) -> torch.Tensor:
        """The current ρ (0 for variants without a learned correlation)."""
        if self.composition is None:
            return torch.zeros(())
        return self.composition.rho

    def components(self) -> list[tuple[LossModule, float]]:
        """The active component losses of the variant, in objective order, each with the
        current factor on its weight (the warm-up ramps; 1 for reconstruction)."""
        relation = self.relation_scale
        weighted = (
            (self.reconstruction, 1.0),
            (self.prior, self.prior_scale),
            (self.composition, relation),
            (self.reversal, relation),
        )
        return [(m, scale) for m, scale in weighted if m is not None]

    def _ramp(self, warmup_steps: int) -> float:
        return min(1.0, self.train_calls.item() / warmup_steps) if warmup_steps else 1.0

    @property
    def relation_scale(self) -> float:
        """The current factor on the composition and reversal weights (1 without warm-up)."""
        return self._ramp(self.relation_warmup_steps)

    @property
    def prior_scale(self) -> float:
        """The current factor on the prior weight (1 without warm-up)."""
        return self._ramp(self.prior_warmup_steps)

    def _flat_input(self, tensordict: TensorDictBase) -> tuple[TensorDictBase, torch.Size]:
        """A shallow copy of the input with batch size ``[N]`` (``*B`` flattened), and ``B``."""
        pixels = get_checked(tensordict, self.tensor_keys.pixels, "DLAMLoss")
        if pixels.ndim < 5:
            raise ValueError(
                f"{self.tensor_keys.pixels!r} has shape {tuple(pixels.shape)}; "
                "expected [*B, 3, C, H, W]"
            )
        batch_shape = pixels.shape[:-4]
        td = tensordict.copy()
        if td.batch_size != batch_shape:
            td.batch_size = batch_shape
        if len(batch_shape) != 1:
            td = td.reshape(-1)
        return td, batch_shape

    def encode(self, tensordict: TensorDictBase, *, target: bool = False) -> TensorDictBase:
        """Run the encoder module on ``tensordict`` (in place) under ``encoder_params``, or
        under ``target_encoder_params`` (no gradient; the EMA copy with ``delay_encoder``)."""
        params = self.target_encoder_params if target else self.encoder_params
        with params.to_module(self.encoder):
            return self.triplet_encoder(tensordict)

    @dispatch
    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        """The loss entries of a triplet batch (see the class docstring for the keys)."""
        if self.training:
            self.train_calls += 1
        td, batch_shape = self._flat_input(tensordict)
        with (
            self.encoder_params.to_module(self.encoder),
            self.decoder_params.to_module(self.decoder),
        ):
            td = self.model(td)
        out = TensorDict()
        for component, scale in self.components():
            terms = component(td)
            if scale != 1.0:
                for key in [k for k in terms.keys() if k.startswith("loss_")]:
                    terms.set(key, terms.get(key) * scale)
            out.update(terms)
        if self.relation_warmup_steps:
            out.set("relation_scale", torch.tensor(self.relation_scale))
        if self.prior_warmup_steps and self.prior is not None:
            out.set("prior_scale", torch.tensor(self.prior_scale))
        if self.composition is None:
            out.set("rho", self.rho.detach())
        keys = self.tensor_keys
        if self.quantized:
            vq_losses = [td.get(getattr(keys, f"vq_loss_{p}")) for p in FORWARD_PAIRS]
            if self.reduction == "mean":
                vq = torch.stack([v.mean() for v in vq_losses]).mean()
            else:
                vq = torch.stack(vq_losses).mean(0)
                vq = vq.sum() if self.reduction == "sum" else vq
            out.set("loss_vq", self.vq_coef * vq)
            if self.num_codes is not None:
                codes = torch.stack([td.get(getattr(keys, f"code_{p}")) for p in FORWARD_PAIRS])
                out.set("perplexity", VectorQuantizer.perplexity(codes, self.num_codes))
        with torch.no_grad():
            log_vars = torch.stack([td.get(getattr(keys, f"log_var_{p}")) for p in FORWARD_PAIRS])
            locs = torch.stack([td.get(getattr(keys, f"loc_{p}")) for p in FORWARD_PAIRS])
            out.set("sigma_mean", (0.5 * log_vars).exp().mean())
            out.set("loc_abs_mean", locs.abs().mean())
        if self.reduction == "none" and len(batch_shape) != 1:
            for key in [k for k in out.keys() if k.startswith("loss_")]:
                out.set(key, out.get(key).reshape(batch_shape))
        return out

    @staticmethod
    def total(losses: TensorDictBase) -> torch.Tensor:
        """The objective: the sum of every ``loss_*`` entry."""
        return sum(value for key, value in losses.items() if key.startswith("loss_"))
