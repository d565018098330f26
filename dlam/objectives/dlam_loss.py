"""The full pretraining objective: encode, decode and the weighted component losses."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictSequential
from tensordict.utils import NestedKey
from torchrl.objectives import LossModule

from dlam.keys import FORWARD_PAIRS, LATENT_KEY, PAIRS, PIXELS_KEY, code_key, loc_key, log_var_key
from dlam.modules.decoder import SourceConditionedDecoder
from dlam.modules.encoder import TransitionEncoder
from dlam.modules.quantizer import VectorQuantizer
from dlam.modules.triplet import TripletDecoder, TripletEncoder
from dlam.objectives.composition import CompositionLoss
from dlam.objectives.prior import PriorLoss
from dlam.objectives.reconstruction import ReconstructionLoss
from dlam.objectives.reversal import ReversalLoss
from dlam.variants import VariantSpec, get_variant

__all__ = ["DLAMLoss"]


class DLAMLoss(LossModule):
    """``λ_rec L_rec + λ_prior L_prior + λ_comp L_comp + λ_rev L_rev`` for one of the six variants.

    Takes a triplet batch, encodes the pairs ab, bc, ac (and ba when reversal is on) in one encoder
    pass, decodes the three forward pairs from their means in one decoder pass, and runs the
    component losses of the variant. Each ``loss_*`` entry is already weighted, so their sum is the
    objective.

    Args:
        encoder (TransitionEncoder): F_φ; its head mode must match the variant.
        decoder (SourceConditionedDecoder): D_ω.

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

    Keys:
        - in: ``pixels`` ``[B, 3, C, H, W]``.
        - out: ``loss_rec``, ``rec_mse``; per variant ``loss_prior``, ``kl``, ``loss_comp``,
          ``comp_discrepancy``, ``rho``, ``loss_rev``, ``rev_discrepancy``, ``loss_vq``,
          ``perplexity``; diagnostics ``sigma_mean`` and ``loc_abs_mean`` (all scalars).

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
    """

    @dataclass
    class _AcceptedKeys:
        """Configurable keys.

        Attributes:
            pixels (NestedKey): triplet frames ``[B, 3, C, H, W]``. Defaults to ``"pixels"``.
        """

        pixels: NestedKey = PIXELS_KEY

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys

    def __init__(
        self,
        encoder: TransitionEncoder,
        decoder: SourceConditionedDecoder,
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
    ) -> None:
        super().__init__()
        spec = get_variant(variant)
        if encoder.head.mode != spec.head:
            raise ValueError(
                f"variant {spec.name!r} needs a {spec.head!r} head; the encoder has "
                f"{encoder.head.mode!r} (build it with build_encoder(cfg, {spec.name!r}))"
            )
        if (encoder.num_latents, encoder.latent_dim) != (decoder.num_latents, decoder.latent_dim):
            raise ValueError(
                f"encoder writes [K={encoder.num_latents}, d={encoder.latent_dim}] tokens; decoder "
                f"reads [K={decoder.num_latents}, d={decoder.latent_dim}]"
            )
        self.variant = spec
        self.encoder = encoder
        self.decoder = decoder
        self.vq_coef = vq_coef
        self.pairs = PAIRS if spec.reversal else FORWARD_PAIRS
        self.triplet_encoder = TripletEncoder(encoder, pairs=self.pairs)
        self.triplet_decoder = TripletDecoder(decoder)
        self.model = TensorDictSequential(self.triplet_encoder, self.triplet_decoder)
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
            coef=rec_coef, change_weight=rec_change_weight, change_threshold=rec_change_threshold
        )
        self.prior = (
            PriorLoss(free_nats=free_nats, free_nats_mode=free_nats_mode, coef=prior_coef)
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
            )
            if spec.composition is not None
            else None
        )
        self.reversal = (
            ReversalLoss(
                lambda_log_var=lambda_log_var if spec.head == "gaussian" else 0.0,
                coef=rev_coef,
                scale_invariant=scale_invariant_relations,
            )
            if spec.reversal
            else None
        )

    def _forward_value_estimator_keys(self, **kwargs) -> None:
        pass

    def set_keys(self, **kwargs) -> None:
        super().set_keys(**kwargs)
        pixels = self.tensor_keys.pixels
        for module in (self.triplet_encoder, self.triplet_decoder):
            module.pixels_key = pixels
            module.in_keys = [pixels, *module.in_keys[1:]]
        self.reconstruction.set_keys(pixels=pixels)

    @property
    def in_keys(self) -> list[NestedKey]:
        return [self.tensor_keys.pixels]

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

    def forward(self, tensordict: TensorDictBase) -> TensorDict:
        if self.training:
            self.train_calls += 1
        td = self.model(tensordict.copy())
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
        if self.encoder.quantizer is not None:
            vq = torch.stack(
                [td.get((LATENT_KEY, p, "vq_loss")).mean() for p in FORWARD_PAIRS]
            ).mean()
            codes = torch.stack([td.get(code_key(p)) for p in FORWARD_PAIRS])
            out.set("loss_vq", self.vq_coef * vq)
            out.set(
                "perplexity", VectorQuantizer.perplexity(codes, self.encoder.quantizer.num_codes)
            )
        with torch.no_grad():
            log_vars = torch.stack([td.get(log_var_key(p)) for p in FORWARD_PAIRS])
            locs = torch.stack([td.get(loc_key(p)) for p in FORWARD_PAIRS])
            out.set("sigma_mean", (0.5 * log_vars).exp().mean())
            out.set("loc_abs_mean", locs.abs().mean())
        return out

    @staticmethod
    def total(losses: TensorDictBase) -> torch.Tensor:
        """The objective: the sum of every ``loss_*`` entry."""
        return sum(value for key, value in losses.items() if key.startswith("loss_"))
