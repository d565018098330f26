"""Self-describing pretrained folders: a trained encoder or policy that loads from JSON and
safetensors alone (no pickle, no training checkpoint, no hub).

Layout (written by :func:`save_pretrained`, read by :func:`from_pretrained`)::

    <folder>/
        config.json          {"format": "dlam-pretrained", "version": 1,
                              "kind": "encoder" | "policy", "step", "config" (the resolved
                              training run config), "source" (the checkpoint it came from),
                              "weights": {"file", "sha256"}, and
                              encoder: "variant", "model_config", "loss_options"
                              policy:  "actor_config", "encoder" (the encoder record),
                                       "replan_every", "render", "data" (path, sha256),
                                       "normalization" (mode,
                                       features, the tensor names of the statistics)}
        model.safetensors    encoder: the DLAMLoss state dict (encoder, decoder, ρ, VQ codebook);
                             policy: the actor's, the normaliser's ``mean`` / ``scale`` buffers
                             included; metadata {"format", "kind", "step"}
        README.md            the model card: what it is, how it was trained, how to load it

:class:`~dlam.training.Pretrained` and :class:`~dlam.training.LoadedPolicy` carry the same
functions as methods (``pre.save_pretrained(dir)``, ``Pretrained.from_pretrained(dir)``).

Examples:
    >>> pre = load_pretrained("runs/pretrain/dlam-seed0")  # doctest: +SKIP
    >>> save_pretrained(pre, "models/dlam-metaworld")  # doctest: +SKIP
    >>> pre = from_pretrained("models/dlam-metaworld")  # doctest: +SKIP
"""

from __future__ import annotations

import hashlib
import inspect
import json
import os
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch
from safetensors import SafetensorError, safe_open
from safetensors.torch import load_model, save_model
from torch import nn

from dlam.configs.presets import departures_markdown
from dlam.modules import ModelConfig
from dlam.modules.flow_actor import FlowActorConfig, FlowMatchingActor
from dlam.objectives import DLAMLoss
from dlam.training.checkpoint import MANIFEST_FILE, CheckpointError
from dlam.training.model import make_loss
from dlam.training.policy import LoadedPolicy
from dlam.training.pretrained import Pretrained
from dlam.variants import get_variant

__all__ = [
    "ENCODER_KIND",
    "FOLDER_KINDS",
    "POLICY_FOLDER_KIND",
    "PRETRAINED_FORMAT",
    "PRETRAINED_VERSION",
    "PretrainedFolderError",
    "from_pretrained",
    "is_pretrained_folder",
    "read_pretrained_config",
    "save_pretrained",
]

#: ``config.json["format"]`` of a dlam pretrained folder.
PRETRAINED_FORMAT = "dlam-pretrained"
#: The layout version this code writes and reads.
PRETRAINED_VERSION = 1
#: ``config.json["kind"]`` of a folder holding a pretrained transition model (:class:`Pretrained`).
ENCODER_KIND = "encoder"
#: ``config.json["kind"]`` of a folder holding a flow-matching policy (:class:`LoadedPolicy`).
POLICY_FOLDER_KIND = "policy"
#: The kinds a folder can hold, with the class each loads into.
FOLDER_KINDS: dict[str, type] = {ENCODER_KIND: Pretrained, POLICY_FOLDER_KIND: LoadedPolicy}
CONFIG_FILE = "config.json"
WEIGHTS_FILE = "model.safetensors"
CARD_FILE = "README.md"
_FILES = (CONFIG_FILE, WEIGHTS_FILE, CARD_FILE)
#: Options reported as departures from the paper wherever they are used (README, "Departures
#: from the paper"): ``model_size`` fields, :class:`DLAMLoss` options and ``optim.rho_lr_scale``.
_DEPARTURES = (
    "fusion",
    "decoder_source_mask_ratio",
    "decoder_latent_broadcast",
    "decoder_latent_norm",
    "log_var_init",
    "relation_warmup_steps",
    "prior_warmup_steps",
    "rec_change_weight",
    "free_nats_mode",
    "scale_invariant_relations",
    "rho_lr_scale",
)


class PretrainedFolderError(CheckpointError):
    """A directory is not a (readable) dlam pretrained folder, or holds the other kind."""


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _jsonable(value: Any) -> Any:
    """``value`` with tuples as lists, so it survives a JSON round trip unchanged."""
    return json.loads(json.dumps(value, default=str))


# -- what a folder says ------------------------------------------------------------------------


def _loss_defaults() -> dict[str, Any]:
    """The keyword defaults of :class:`DLAMLoss`."""
    return {
        name: p.default
        for name, p in inspect.signature(DLAMLoss.__init__).parameters.items()
        if p.kind is inspect.Parameter.KEYWORD_ONLY and p.default is not inspect.Parameter.empty
    }


def _changed_settings(
    model_config: ModelConfig | None, loss_options: Mapping[str, Any]
) -> dict[str, Any]:
    """``model_size.<field>`` / ``model.<option>`` → value, for every setting off its default."""
    changed: dict[str, Any] = {}
    if model_config is not None:
        defaults = ModelConfig().to_dict()
        for name, value in model_config.to_dict().items():
            if defaults.get(name) != value:
                changed[f"model_size.{name}"] = value
    loss_defaults = _loss_defaults()
    for name, value in loss_options.items():
        if loss_defaults.get(name, object()) != value:
            changed[f"model.{name}"] = value
    return changed


def _trained_on(run_config: Mapping[str, Any] | None) -> str | None:
    """The training data of a run config (``data_path`` or ``data.path``), when recorded."""
    if not run_config:
        return None
    data = run_config.get("data")
    path = run_config.get("data_path") or (data.get("path") if isinstance(data, Mapping) else None)
    return None if path is None else str(path)


def _planned_steps(run_config: Mapping[str, Any] | None) -> Any:
    trainer = (run_config or {}).get("trainer")
    return trainer.get("steps") if isinstance(trainer, Mapping) else None


def _encoder_config(pre: Pretrained) -> dict[str, Any]:
    return {
        "variant": pre.variant,
        "model_config": pre.model_config.to_dict(),
        "loss_options": dict(pre.loss_options),
    }


def _policy_config(policy: LoadedPolicy, state_names: list[str]) -> dict[str, Any]:
    normalization = dict(policy.normalization or policy.actor.normalizer.describe())
    normalization["tensors"] = [n for n in state_names if n.startswith("normalizer.")]
    return {
        "actor_config": policy.config.to_dict(),
        "encoder": None if policy.encoder is None else dict(policy.encoder),
        "replan_every": policy.replan_every,
        "render": None if policy.render is None else dict(policy.render),
        "data": None if policy.data is None else dict(policy.data),
        "normalization": normalization,
    }


def _card(config: Mapping[str, Any]) -> str:
    """The model card ``README.md`` of a folder's ``config.json``."""
    kind, step, run = config["kind"], config["step"], config.get("config") or {}
    data, planned, source = _trained_on(run), _planned_steps(run), config.get("source")
    lines: list[str] = []
    if kind == ENCODER_KIND:
        variant = config["variant"]
        model = ModelConfig.from_dict(config["model_config"])
        spec = get_variant(variant)
        title = f"{variant} latent-action model (dlam)"
        relations = ", ".join(
            part
            for part, on in (
                (f"{spec.composition} composition", spec.composition is not None),
                ("reversal", spec.reversal),
                ("KL prior", spec.prior),
                ("learned ρ", spec.learn_rho),
            )
            if on
        )
        what = (
            f"A pretrained transition model of the `{variant}` variant ({spec.head} head"
            f"{', ' + relations if relations else ''}): "
            f"the encoder maps a frame pair `[B, 3, {model.image_size}, {model.image_size}]` "
            f"to K = {model.num_latents} latent tokens of width d = {model.latent_dim} "
            "(`loc, log_var = encoder(source, target)`); the source-conditioned decoder "
            "reconstructs the target from the source and the means."
        )
        changed = _changed_settings(model, config.get("loss_options", {}))
        optim = run.get("optim")
        rho_lr_scale = optim.get("rho_lr_scale", 1) if isinstance(optim, Mapping) else 1
        if rho_lr_scale != 1:
            changed["optim.rho_lr_scale"] = rho_lr_scale
        load = "from dlam.training import Pretrained\n\npre = Pretrained.from_pretrained(PATH)"
        use = "loc, log_var = pre.encoder(source, target)"
    else:
        actor = FlowActorConfig.from_dict(config["actor_config"])
        encoder = config.get("encoder")
        policy_group = run.get("policy")
        name = policy_group.get("name") if isinstance(policy_group, Mapping) else None
        variant = (
            "policy" + (f"/{name}" if name else "") + (f"/{encoder['variant']}" if encoder else "")
        )
        title = f"dlam flow-matching policy ({variant})"
        latents = (
            f"and the latent means of the views {list(actor.latent_views)} of the encoder "
            f"`{encoder.get('variant')}` (step {encoder.get('step')}, from {encoder.get('path')})"
            if encoder
            else "(action-only: no latent stream)"
        )
        what = (
            f"A flow-matching policy that generates chunks of H = {actor.horizon} actions "
            f"(A = {actor.action_dim}) {latents}, conditioned on the views {list(actor.views)} "
            f"at {actor.image_size} px, the instruction"
            + (f" and a {actor.state_dim}-dim state" if actor.state_dim else "")
            + f"; re-plans every {config.get('replan_every')} actions. Normalisation: "
            f"`{config['normalization'].get('mode')}` (the statistics are buffers in "
            "`model.safetensors`)."
        )
        changed = {}
        load = (
            "from dlam.training import LoadedPolicy\n\npolicy = LoadedPolicy.from_pretrained(PATH)"
        )
        use = "actions, latents = policy.actor.generate(batch)"
    lines += [
        "---",
        "library_name: dlam",
        "tags:",
        "- dlam",
        "- robotics",
        f"- {'latent-action-model' if kind == ENCODER_KIND else 'flow-matching-policy'}",
        "---",
        "",
        f"# {title}",
        "",
        what,
        "",
        "## Training",
        "",
        f"- variant: `{variant}`",
        f"- steps: {step}" + (f" (of {planned} planned)" if planned not in (None, step) else ""),
        f"- data: {f'`{data}`' if data else 'not recorded'}",
        f"- source checkpoint: {f'`{source}`' if source else 'none'}",
    ]
    if kind == ENCODER_KIND:
        departures = {k: v for k, v in changed.items() if k.split(".", 1)[1] in _DEPARTURES}
        others = {k: v for k, v in changed.items() if k not in departures}
        lines.append(
            "- departures from the paper: "
            + (", ".join(f"`{k}={v}`" for k, v in departures.items()) or "none recorded")
        )
        preset = run.get("preset") if isinstance(run.get("preset"), Mapping) else {}
        if preset.get("name"):
            lines.append(
                f"- preset: `{preset['name']}` (departures it lists: "
                f"{departures_markdown(preset.get('departures'))})"
            )
        lines.append(
            "- other settings off their defaults: "
            + (", ".join(f"`{k}={v}`" for k, v in others.items()) or "none")
        )
    else:
        render = config.get("render")
        lines.append(
            "- render of the training data: "
            + (f"`{render.get('simulator')}`, recorded in config.json" if render else "none")
        )
        features = config["normalization"].get("features") or {}
        sources = {
            n: f["source"] for n, f in features.items() if isinstance(f, Mapping) and "source" in f
        }
        if sources:
            lines.append(
                "- normalisation statistics: "
                + "; ".join(f"`{n}` from {source}" for n, source in sources.items())
            )
    lines += [
        "",
        'The full run config is `config.json["config"]`.',
        "",
        "## Loading",
        "",
        "Needs only the `dlam` package and safetensors (no pickle is read):",
        "",
        "```python",
        load.replace("PATH", '"path/to/this/folder"'),
        use,
        "```",
        "",
    ]
    return "\n".join(lines)


# -- writing -----------------------------------------------------------------------------------


def _check_target(directory: Path, overwrite: bool) -> None:
    if not directory.exists():
        return
    if not overwrite:
        raise FileExistsError(f"{directory} exists; pass overwrite=True to replace it.")
    if not directory.is_dir():
        raise FileExistsError(f"{directory} exists and is not a directory.")
    entries = {p.name for p in directory.iterdir()}
    if entries and not (entries <= set(_FILES) and CONFIG_FILE in entries):
        raise FileExistsError(
            f"{directory} holds other files ({sorted(entries - set(_FILES))}); overwrite only "
            "replaces a dlam pretrained folder."
        )


def save_pretrained(
    model: Pretrained | LoadedPolicy, directory: str | os.PathLike, *, overwrite: bool = False
) -> Path:
    """Write ``model`` as a self-describing folder (layout in the module docstring).

    The files go into a hidden sibling directory renamed into place when all are on disk.

    Args:
        model: a :class:`Pretrained` (``load_pretrained``) or a :class:`LoadedPolicy`
            (``load_policy``).
        directory: the folder to write.

    Keyword Args:
        overwrite: replace an existing pretrained folder at ``directory``. Defaults to
            ``False``.

    Returns:
        ``directory``.

    Raises:
        TypeError: ``model`` is neither kind.
        FileExistsError: ``directory`` exists (and ``overwrite`` is false, or it is not a
            pretrained folder).
    """
    directory = Path(directory)
    if isinstance(model, Pretrained):
        kind, module = ENCODER_KIND, model.loss
        described = _encoder_config(model)
        run_config = model.config
    elif isinstance(model, LoadedPolicy):
        kind, module = POLICY_FOLDER_KIND, model.actor
        described = _policy_config(model, list(model.actor.state_dict()))
        run_config = model.run_config
    else:
        raise TypeError(
            f"save_pretrained takes a Pretrained or a LoadedPolicy, got {type(model).__name__}."
        )
    _check_target(directory, overwrite)
    tmp = directory.with_name(f".{directory.name}.tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    try:
        weights = tmp / WEIGHTS_FILE
        save_model(
            module,
            str(weights),
            metadata={"format": PRETRAINED_FORMAT, "kind": kind, "step": str(model.step)},
        )
        config = _jsonable(
            {
                "format": PRETRAINED_FORMAT,
                "version": PRETRAINED_VERSION,
                "kind": kind,
                "step": int(model.step),
                **described,
                "config": dict(run_config or {}),
                "source": None if model.path is None else str(model.path),
                "weights": {"file": WEIGHTS_FILE, "sha256": _sha256(weights)},
            }
        )
        (tmp / CONFIG_FILE).write_text(json.dumps(config, indent=1))
        (tmp / CARD_FILE).write_text(_card(config))
        if directory.exists():
            shutil.rmtree(directory)
        tmp.rename(directory)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return directory


# -- reading -----------------------------------------------------------------------------------


def is_pretrained_folder(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a directory whose ``config.json`` has the pretrained-folder format
    (nothing else is checked; :func:`read_pretrained_config` checks the rest)."""
    config_file = Path(path) / CONFIG_FILE
    try:
        config = json.loads(config_file.read_text())
    except (OSError, ValueError):
        return False
    return isinstance(config, dict) and config.get("format") == PRETRAINED_FORMAT


def read_pretrained_config(
    directory: str | os.PathLike, *, kind: str | None = None
) -> dict[str, Any]:
    """The checked ``config.json`` of a pretrained folder.

    Args:
        directory: the folder.

    Keyword Args:
        kind: require this kind (one of :data:`FOLDER_KINDS`); ``None`` accepts both.

    Raises:
        PretrainedFolderError: no such folder, a training checkpoint or another library's
            folder, another version, the other kind, or weights that do not match the
            recorded SHA-256.
    """
    directory = Path(directory)
    if kind is not None and kind not in FOLDER_KINDS:
        raise ValueError(f"Unknown kind {kind!r}; valid kinds: {sorted(FOLDER_KINDS)}.")
    config_file = directory / CONFIG_FILE
    if not config_file.is_file():
        raise PretrainedFolderError(
            f"{directory} is not a dlam pretrained folder: {CONFIG_FILE} is missing."
        )
    try:
        config = json.loads(config_file.read_text())
    except json.JSONDecodeError as err:
        raise PretrainedFolderError(f"{config_file} is not valid JSON: {err}.") from err
    if not isinstance(config, dict) or config.get("format") != PRETRAINED_FORMAT:
        hint = (
            " It is a training checkpoint: load it with load_pretrained / load_policy, then "
            "write a folder with save_pretrained."
            if (directory / MANIFEST_FILE).is_file()
            else ""
        )
        found = config.get("format") if isinstance(config, dict) else type(config).__name__
        raise PretrainedFolderError(
            f"{config_file} has format {found!r}, expected {PRETRAINED_FORMAT!r}: not a dlam "
            f"pretrained folder.{hint}"
        )
    if config.get("version") != PRETRAINED_VERSION:
        raise PretrainedFolderError(
            f"{config_file} has version {config.get('version')!r}; this dlam reads version "
            f"{PRETRAINED_VERSION}."
        )
    found = config.get("kind")
    if found not in FOLDER_KINDS:
        raise PretrainedFolderError(
            f"{config_file} has kind {found!r}; valid kinds: {sorted(FOLDER_KINDS)}."
        )
    if kind is not None and found != kind:
        raise PretrainedFolderError(
            f"{directory} holds a dlam {found} (config.json kind {found!r}), not a {kind}: load "
            f"it with {FOLDER_KINDS[found].__name__}.from_pretrained (or from_pretrained)."
        )
    weights = directory / WEIGHTS_FILE
    if not weights.is_file():
        raise PretrainedFolderError(f"{directory} has no {WEIGHTS_FILE}.")
    expected = (config.get("weights") or {}).get("sha256")
    if expected is not None and _sha256(weights) != expected:
        raise PretrainedFolderError(
            f"{weights} does not match the SHA-256 recorded in {CONFIG_FILE} (corrupt or replaced)."
        )
    return config


def _load_weights(module: nn.Module, directory: Path, device: torch.device | str) -> None:
    weights = directory / WEIGHTS_FILE
    try:
        with safe_open(str(weights), framework="pt") as f:
            metadata = f.metadata() or {}
        if metadata.get("format") != PRETRAINED_FORMAT:
            raise PretrainedFolderError(f"{weights} was not written by save_pretrained.")
        load_model(module, str(weights), strict=True, device=str(device))
    except (SafetensorError, RuntimeError) as err:
        raise PretrainedFolderError(
            f"{weights} does not fit the model its config.json describes: {err}"
        ) from err


def from_pretrained(
    directory: str | os.PathLike,
    *,
    kind: str | None = None,
    device: torch.device | str = "cpu",
) -> Pretrained | LoadedPolicy:
    """Rebuild the model of a pretrained folder from ``config.json`` and load its weights.

    Args:
        directory: a folder written by :func:`save_pretrained`.

    Keyword Args:
        kind: require ``"encoder"`` or ``"policy"``; ``None`` loads either.
        device: where to put the modules.

    Returns:
        A :class:`Pretrained` (encoder folders) or a :class:`LoadedPolicy` (policy folders), in
        eval mode, with ``path`` the folder.

    Raises:
        PretrainedFolderError: see :func:`read_pretrained_config`; weights that do not fit.
    """
    directory = Path(directory)
    config = read_pretrained_config(directory, kind=kind)
    step = int(config.get("step", 0))
    try:
        if config["kind"] == ENCODER_KIND:
            variant = get_variant(config["variant"]).name
            model_config = ModelConfig.from_dict(config["model_config"])
            loss_options = dict(config.get("loss_options", {}))
            loss = make_loss(model_config, variant, **loss_options)
        else:
            actor_config = FlowActorConfig.from_dict(config["actor_config"])
            actor = FlowMatchingActor(actor_config)
    except (KeyError, TypeError, ValueError) as err:
        raise PretrainedFolderError(
            f"{directory}/{CONFIG_FILE} does not describe a {config['kind']}: {err}"
        ) from err
    if config["kind"] == ENCODER_KIND:
        _load_weights(loss, directory, device)
        return Pretrained.from_loss(loss, config, step=step, path=directory, device=device)
    _load_weights(actor, directory, device)
    return LoadedPolicy.from_description(actor, config, step=step, path=directory, device=device)
