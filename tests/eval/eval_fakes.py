"""Hand-built encoders and decoders whose residuals and reconstructions are known exactly."""

from __future__ import annotations

import torch
from tensordict import TensorDict

from dlam.eval import EvalModel
from dlam.keys import INDEX_KEY
from dlam.modules import TransitionOutput
from dlam.variants import get_variant

IMAGE = 16
K, D = 4, 3 * IMAGE * IMAGE // 4  # K * d = C * H * W: the oracle latent holds a whole frame


class FrameDifferenceEncoder:
    """``z(i → j) = (f(O_j) − f(O_i)) / s(j − i)`` with a fixed frame feature f.

    Keyword Args:
        mode: ``"additive"`` (s = 1: exactly additive and antisymmetric), ``"normalized"``
            (s = √|j − i|: C_h(z_1:h) = z_direct exactly) or ``"constant"`` (z ≡ c).
        project: map frames through a fixed random linear map to ``[K, d]`` (else the identity,
            which needs ``K * d = C * H * W``).
    """

    def __init__(
        self,
        *,
        mode: str = "additive",
        num_latents: int = K,
        latent_dim: int = D,
        project: bool = False,
        seed: int = 0,
    ) -> None:
        self.mode = mode
        self.num_latents, self.latent_dim = num_latents, latent_dim
        gen = torch.Generator().manual_seed(seed)
        self.weight = (
            torch.randn(3 * IMAGE * IMAGE, num_latents * latent_dim, generator=gen) / 20
            if project
            else None
        )
        self.constant = torch.randn(num_latents, latent_dim, generator=gen)

    def features(self, frames: torch.Tensor) -> torch.Tensor:
        flat = frames.flatten(2)
        if self.weight is not None:
            flat = flat @ self.weight
        return flat.unflatten(-1, (self.num_latents, self.latent_dim))

    def encode_pairs(self, frames: torch.Tensor, pairs: list[tuple[int, int]]) -> TransitionOutput:
        f = self.features(frames)  # [B, T, K, d]
        locs = []
        for i, j in pairs:
            if self.mode == "constant":
                locs.append(self.constant.expand(frames.shape[0], -1, -1))
                continue
            scale = abs(j - i) ** 0.5 if self.mode == "normalized" else 1.0
            locs.append((f[:, j] - f[:, i]) / scale)
        loc = torch.stack(locs)
        return TransitionOutput(loc, torch.zeros_like(loc))


class AddDecoder:
    """``Ô = O_source + z`` (with the identity encoder: a perfect decoder)."""

    def __call__(self, source: torch.Tensor, loc: torch.Tensor) -> torch.Tensor:
        return source + loc.reshape(source.shape)


class CopyDecoder:
    """Ignores z: returns the source."""

    def __call__(self, source: torch.Tensor, loc: torch.Tensor) -> torch.Tensor:
        return source.clone()


def fake_model(encoder, decoder, variant: str = "alam") -> EvalModel:
    return EvalModel(encoder, decoder, get_variant(variant), 0.0, name=variant)


def random_windows(num_windows: int = 6, num_segments: int = 10, seed: int = 0) -> TensorDict:
    """Windows of smooth random frames (every pixel changes), 2 windows per episode."""
    gen = torch.Generator().manual_seed(seed)
    pixels = torch.rand(num_windows, num_segments + 1, 3, IMAGE, IMAGE, generator=gen) * 255
    return TensorDict(
        {
            "pixels": pixels.round().to(torch.uint8),
            "episode": torch.arange(num_windows) // 2,
            INDEX_KEY: torch.zeros(num_windows, dtype=torch.long),
        },
        [num_windows],
    )
