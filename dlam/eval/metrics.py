"""Image metrics of the reconstruction diagnostics: PSNR, SSIM, change-region PSNR, LPIPS status.

Every metric returns one value per image (``[B]``) so that the span sweeps can average per window
first (DESIGN §6). Predictions are clamped to [0, 1] before any metric.
"""

from __future__ import annotations

import functools
import importlib.util

import torch

__all__ = [
    "LPIPS_NOTE",
    "MAX_PSNR",
    "change_mask",
    "lpips_status",
    "masked_psnr",
    "psnr",
    "ssim",
]

#: The PSNR of a perfect prediction (the MSE is floored at ``10^(-MAX_PSNR / 10)``).
MAX_PSNR = 100.0
#: What metrics and reports say when LPIPS cannot be computed.
LPIPS_NOTE = "not computed (no local backbone weights)"


def _check_images(pred: torch.Tensor, target: torch.Tensor) -> None:
    if pred.shape != target.shape or pred.ndim != 4:
        raise ValueError(
            f"pred {tuple(pred.shape)} and target {tuple(target.shape)} must both be [B, C, H, W]"
        )


def _mse_to_psnr(mse: torch.Tensor) -> torch.Tensor:
    return -10.0 * torch.log10(mse.clamp_min(10 ** (-MAX_PSNR / 10)))


def psnr(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Peak signal-to-noise ratio in dB of images in [0, 1] (peak 1), one value per image.

    Args:
        pred: float ``[B, C, H, W]``; clamped to [0, 1].
        target: float ``[B, C, H, W]`` in [0, 1].

    Returns:
        ``[B]``; ``10 log10(1 / MSE)``, capped at :data:`MAX_PSNR` for a perfect prediction.
    """
    _check_images(pred, target)
    mse = (pred.float().clamp(0, 1) - target.float()).pow(2).flatten(1).mean(-1)
    return _mse_to_psnr(mse)


@functools.lru_cache(maxsize=16)
def _gaussian_band(size: int, win_size: int, sigma: float) -> torch.Tensor:
    """``[size, size − win_size + 1]`` matrix whose columns are the shifted, normalized Gaussian
    window: ``x @ band`` is a valid 1-D Gaussian filter along the last axis."""
    coords = torch.arange(win_size, dtype=torch.float32) - win_size // 2
    g = torch.exp(-coords.pow(2) / (2 * sigma**2))
    g = g / g.sum()
    out = size - win_size + 1
    band = torch.zeros(size, out)
    for j in range(out):
        band[j : j + win_size, j] = g
    return band


def ssim(
    pred: torch.Tensor, target: torch.Tensor, *, win_size: int = 11, sigma: float = 1.5
) -> torch.Tensor:
    """Structural similarity (Wang et al. 2004), one value per image.

    The standard settings: Gaussian window (``win_size``, σ = 1.5), valid filtering,
    ``K1 = 0.01``, ``K2 = 0.03``, data range 1, mean over channels and positions (numerically the
    same as ``pytorch_msssim.ssim``). The separable filter runs as two banded matmuls, which is
    much faster on CPU than a grouped convolution.

    Args:
        pred: float ``[B, C, H, W]``; clamped to [0, 1].
        target: float ``[B, C, H, W]`` in [0, 1].

    Keyword Args:
        win_size (int): window side; shrunk to the largest odd size that fits the image.
            Defaults to 11.
        sigma (float): window σ. Defaults to 1.5.

    Returns:
        ``[B]``; 1 for identical images.
    """
    _check_images(pred, target)
    height, width = pred.shape[-2:]
    side = min(height, width)
    win_size = min(win_size, side if side % 2 else side - 1)
    if win_size < 3:
        raise ValueError(f"images of {height}x{width} pixels are too small for SSIM")
    x, y = pred.float().clamp(0, 1), target.float()
    rows = _gaussian_band(height, win_size, sigma).to(x.device).T  # [H', H]
    cols = _gaussian_band(width, win_size, sigma).to(x.device)  # [W, W']

    def blur(t: torch.Tensor) -> torch.Tensor:
        return rows @ (t @ cols)

    c1, c2 = 0.01**2, 0.03**2
    mu_x, mu_y = blur(x), blur(y)
    var_x = blur(x * x) - mu_x.pow(2)
    var_y = blur(y * y) - mu_y.pow(2)
    cov = blur(x * y) - mu_x * mu_y
    luminance = (2 * mu_x * mu_y + c1) / (mu_x.pow(2) + mu_y.pow(2) + c1)
    contrast_structure = (2 * cov + c2) / (var_x + var_y + c2)
    return (luminance * contrast_structure).flatten(1).mean(-1)


def change_mask(
    source: torch.Tensor, target: torch.Tensor, *, threshold: float = 0.1
) -> torch.Tensor:
    """Pixels that differ between source and target: ``max_c |target − source| > threshold``.

    Args:
        source, target: float ``[B, C, H, W]`` in [0, 1].

    Keyword Args:
        threshold (float): the per-pixel change threshold in [0, 1] units. Defaults to 0.1.

    Returns:
        bool ``[B, 1, H, W]``.
    """
    _check_images(source, target)
    return (target.float() - source.float()).abs().amax(1, keepdim=True) > threshold


def masked_psnr(pred: torch.Tensor, target: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """PSNR over the masked pixels only (all channels of a masked pixel count).

    Args:
        pred: float ``[B, C, H, W]``; clamped to [0, 1].
        target: float ``[B, C, H, W]`` in [0, 1].
        mask: bool ``[B, 1, H, W]`` (e.g. :func:`change_mask`).

    Returns:
        ``[B]``; NaN for images with an empty mask (averages must skip them).
    """
    _check_images(pred, target)
    if mask.shape != (pred.shape[0], 1, *pred.shape[-2:]):
        raise ValueError(f"mask {tuple(mask.shape)} must be [B, 1, H, W] for {tuple(pred.shape)}")
    weight = mask.float()
    err = (pred.float().clamp(0, 1) - target.float()).pow(2) * weight
    count = weight.flatten(1).sum(-1) * pred.shape[1]
    out = _mse_to_psnr(err.flatten(1).sum(-1) / count.clamp_min(1))
    return torch.where(count > 0, out, torch.full_like(out, float("nan")))


def lpips_status() -> str:
    """Why no LPIPS number is reported (always a note, never a value).

    LPIPS needs the ``lpips`` package *and* its pretrained backbone weights on disk, and nothing in
    dlam downloads weights. Without the package this is :data:`LPIPS_NOTE`; with it, the
    computation is still not wired in, and the note says so instead of inventing a number.
    """
    if importlib.util.find_spec("lpips") is None:
        return LPIPS_NOTE
    return "not computed (the lpips package is installed but dlam.eval does not call it yet)"
