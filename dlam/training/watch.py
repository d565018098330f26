"""Training you can watch: every ``trainer.eval_every`` steps, decode a fixed held-out batch.

Every evaluation decodes the same few triplets (their ``a → b`` transition) with the true z, with
z = 0 and with another window's z, through :func:`dlam.eval.evaluate` (one span), and logs

- ``watch/reconstruction``: one row per window, source | target | true z | z = 0 | other z
  (:func:`dlam.eval.plots.reconstruction_grid`): an image on TensorBoard and W&B, a PNG
  ``<log_dir>/<exp_name>/images/watch/reconstruction/step_<step>.png`` with the CSV logger;
- ``watch/gap_zero_db`` and ``watch/gap_shuffled_db``: PSNR(true z) − PSNR(z = 0) and
  PSNR(true z) − PSNR(z of another window), dB, mean over the windows (the evaluation's
  ``informativeness`` entries ``gap_zero_db_mean`` / ``gap_shuffled_db_mean``), with the PSNRs
  themselves (``watch/psnr_true_z``, ``psnr_zero_z``, ``psnr_shuffled_z``, ``psnr_copy_source``).

When the z-vs-z = 0 gap stays under ``trainer.eval_min_gap_db`` for ``trainer.eval_patience``
evaluations in a row, a ``latent not used: …`` warning is logged (at each further one too).

The batch is drawn once, from the held-out split when the dataset has one (else from the
training data), with :func:`~dlam.training.data.step_generator` at step 0, which the training
stream never draws: it is the same batch after a resume, and no training generator is touched. The
trainer runs the watch in evaluation mode under ``torch.no_grad()`` with the global RNG forked
(:meth:`~dlam.training.Trainer.train`), so training numbers are those of a run without it.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import Any

import torch
from tensordict import TensorDict
from torchrl.record.loggers import Logger

from dlam.eval.model import EvalModel
from dlam.eval.plots import plot_reconstruction_grid, reconstruction_grid
from dlam.eval.spans import COPY_SOURCE
from dlam.eval.suite import EvalSettings, evaluate
from dlam.keys import EPISODE_KEY, PIXELS_KEY
from dlam.precision import Precision
from dlam.training.data import TripletStream, make_triplet_source, step_generator
from dlam.training.logging import csv_image_dir, log_image

__all__ = ["WATCH_STEP", "LatentWatch", "make_latent_watch", "watch_windows"]

log = logging.getLogger(__name__)

#: The stream step whose generator draws the watched batch (training steps count from 1).
WATCH_STEP = 0

_IMAGE = "watch/reconstruction"


def watch_windows(
    stream: TripletStream,
    data: Mapping[str, Any],
    *,
    sampler: Mapping[str, Any] | None,
    image_size: int,
    num_windows: int,
    seed: int,
) -> tuple[TensorDict, str]:
    """The fixed batch of the watch: ``num_windows`` triplets and where they come from.

    On-disk datasets give triplets of their held-out split (same gaps and cameras as training);
    a dataset without held-out episodes and the synthetic source give triplets of the training
    data, drawn with the watch's own generator.

    Args:
        stream: the training stream (its source is reused when there is no held-out split).
        data: the ``data`` config group.

    Keyword Args:
        sampler: the ``sampler`` settings of on-disk sources.
        image_size: the model's frame side.
        num_windows: triplets drawn.
        seed: the trainer seed.

    Returns:
        ``(windows, origin)``: TensorDict ``[num_windows]`` with ``pixels`` uint8
        ``[W, 3, C, H, W]`` (frames a, a + k, a + 2k) and ``episode`` ``[W]``; ``origin`` in words.
    """
    batch_fn = stream.batch_fn
    origin = f"training data (seed {seed}, step {WATCH_STEP})"
    if data.get("source") != "synthetic":
        heldout = {**(sampler or {}), "split": "heldout"}
        try:
            batch_fn = make_triplet_source(
                data, sampler=heldout, image_size=image_size, batch_size=num_windows, seed=seed
            ).batch_fn
            origin = f"held-out split (seed {seed})"
        except ValueError as err:  # no held-out episode (long enough)
            log.info("the watch draws from the training data: %s", err)
    batch = batch_fn(num_windows, step_generator(seed, WATCH_STEP))
    pixels = batch.get(PIXELS_KEY)
    episodes = batch.get(EPISODE_KEY) if EPISODE_KEY in batch.keys() else torch.arange(num_windows)
    return TensorDict({PIXELS_KEY: pixels, EPISODE_KEY: episodes}, [num_windows]), origin


class LatentWatch:
    """Decodes a fixed batch with the true z, z = 0 and another window's z; logs and warns.

    Args:
        windows (TensorDict): ``[W]`` (W ≥ 2) with ``pixels`` ``[W, n + 1, C, H, W]`` (n ≥ 1;
            triplets: n = 2) and ``episode``; the ``a → a + k`` transition is decoded.

    Keyword Args:
        min_gap_db (float): the z-vs-z = 0 gap (dB) under which an evaluation counts as "latent
            not used". Defaults to 0.5 (the evaluation's collapse threshold).
        patience (int): consecutive such evaluations before the warning. Defaults to 3.
        seed (int): seed of the other-window shuffle. Defaults to 0.
        origin (str): where the windows come from (in the start message).
    """

    def __init__(
        self,
        windows: TensorDict,
        *,
        min_gap_db: float = 0.5,
        patience: int = 3,
        seed: int = 0,
        origin: str = "",
    ) -> None:
        if windows.batch_size[0] < 2:
            raise ValueError(
                f"the watch needs at least 2 windows (another window's z), got {windows.shape[0]}"
            )
        if patience < 1:
            raise ValueError(f"patience must be >= 1, got {patience}")
        self.windows = windows
        self.min_gap_db = float(min_gap_db)
        self.patience = int(patience)
        self.settings = EvalSettings(
            relation_spans=1,
            reconstruction_spans=1,
            batch_size=windows.shape[0],
            num_examples=windows.shape[0],
            seed=seed,
            bands={},
        )
        self.origin = origin
        #: evaluations in a row under ``min_gap_db``, the step of the first (resumed with the run)
        self.low_count, self.low_since = 0, None

    def measure(self, model: EvalModel) -> tuple[dict[str, float], torch.Tensor]:
        """The gaps and PSNRs of ``model`` on the windows, and their reconstruction grid.

        Returns:
            ``({"gap_zero_db", "gap_shuffled_db", "psnr_true_z", "psnr_zero_z",
            "psnr_shuffled_z", "psnr_copy_source"}, grid [H', W', C])``.
        """
        result = evaluate(model, self.windows, self.settings)
        info = result.metrics["informativeness"]
        copy_source = result.metrics["reconstruction"][COPY_SOURCE]["psnr"]["mean"][0]
        values = {
            "gap_zero_db": info["gap_zero_db_mean"],
            "gap_shuffled_db": info["gap_shuffled_db_mean"],
            "psnr_true_z": info["psnr_true_z"]["mean"][0],
            "psnr_zero_z": info["psnr_zero_z"]["mean"][0],
            "psnr_shuffled_z": info["psnr_shuffled_z"]["mean"][0],
            "psnr_copy_source": copy_source,
        }
        return values, result.sweep.examples

    def __call__(
        self, loss: Any, *, step: int, logger: Logger | None, precision: Precision | str = "fp32"
    ) -> dict[str, float]:
        """Evaluate ``loss``'s encoder and decoder at ``step``: log, write the grid, warn.

        The caller puts the networks in evaluation mode under ``torch.no_grad()``
        (:class:`~dlam.training.Trainer` does).

        Args:
            loss (DLAMLoss): the objective; its ``encoder`` (with ``encode_pairs``), ``decoder``,
                ``variant`` and ``rho`` are evaluated.

        Keyword Args:
            step: the training step (the logs' step).
            logger: the run's logger (``None``: only the warning is emitted).
            precision: of the network passes (the trainer's).

        Returns:
            ``{"watch/<name>": value}``, the logged scalars.
        """
        if not hasattr(loss.encoder, "encode_pairs"):
            raise TypeError(
                f"the watch evaluates dlam TransitionEncoders; the loss has a "
                f"{type(loss.encoder).__name__} (set trainer.eval_every=0)"
            )
        model = EvalModel(
            loss.encoder,
            loss.decoder,
            loss.variant,
            float(loss.rho.detach()),
            name=loss.variant.name,
            precision=precision,
        )
        values, examples = self.measure(model)
        metrics = {f"watch/{name}": value for name, value in values.items()}
        if logger is not None:
            logger.log_metrics(metrics, step=step)
            if not log_image(logger, _IMAGE, reconstruction_grid(examples), step):
                folder = csv_image_dir(logger)
                if folder is not None:
                    plot_reconstruction_grid(
                        examples,
                        folder / _IMAGE / f"step_{step:08d}.png",
                        title=f"step {step}: gap vs z = 0 {values['gap_zero_db']:+.2f} dB, "
                        f"vs other z {values['gap_shuffled_db']:+.2f} dB",
                    )
        self._check(values["gap_zero_db"], step)
        return metrics

    def _check(self, gap_zero_db: float, step: int) -> None:
        if not gap_zero_db >= self.min_gap_db:  # NaN counts as unused
            self.low_count += 1
            self.low_since = step if self.low_since is None else self.low_since
        else:
            self.low_count, self.low_since = 0, None
        if self.low_count >= self.patience:
            log.warning(
                "latent not used: at step %d, decoding the watched batch with the true z beats "
                "z = 0 by %+.2f dB, under %g dB (trainer.eval_min_gap_db) for %d evaluations in a "
                "row since step %d: the decoder ignores the latent",
                step,
                gap_zero_db,
                self.min_gap_db,
                self.low_count,
                self.low_since,
            )

    def state_dict(self) -> dict[str, Any]:
        """``{"low_count", "low_since"}``: the current run of evaluations under the threshold
        and its first step (saved in ``trainer.pt``)."""
        return {"low_count": self.low_count, "low_since": self.low_since}

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Continue from a :meth:`state_dict` (an empty one: no low-gap evaluation yet)."""
        self.low_count = int(state.get("low_count", 0))
        since = state.get("low_since")
        self.low_since = None if since is None else int(since)


def make_latent_watch(
    stream: TripletStream,
    data: Mapping[str, Any],
    *,
    sampler: Mapping[str, Any] | None,
    image_size: int,
    settings: Any,
) -> LatentWatch | None:
    """The watch of a pretraining run, or ``None`` when ``settings.eval_every`` is 0.

    Args:
        stream: the training stream.
        data: the ``data`` config group.

    Keyword Args:
        sampler: the ``sampler`` settings.
        image_size: the model's frame side.
        settings (TrainerConfig): ``eval_every``, ``eval_windows``, ``eval_min_gap_db``,
            ``eval_patience``, ``seed``.
    """
    if not settings.eval_every:
        return None
    windows, origin = watch_windows(
        stream,
        data,
        sampler=sampler,
        image_size=image_size,
        num_windows=settings.eval_windows,
        seed=settings.seed,
    )
    return LatentWatch(
        windows,
        min_gap_db=settings.eval_min_gap_db,
        patience=settings.eval_patience,
        seed=settings.seed,
        origin=origin,
    )
