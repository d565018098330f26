"""Canonical TensorDict keys of dlam, with their shapes.

Every module, loss, transform and sampler defaults to these keys and accepts overrides
(``set_keys`` on losses, ``in_keys``/``out_keys`` on modules). Policy-side keys follow
:mod:`torchrl.data.vla.schema` wherever it has a name.

Pretraining (a triplet batch, batch size ``[B]``)::

    pixels            uint8 or float [B, 3, C, H, W]   frames a, a + k, a + 2k
    episode           int64 [B]                        episode id of the triplet
    frame_index       int64 [B]                        frame index of a inside its episode
    gap               int64 [B]                        the frame gap k
    ("latent", p, "loc")      float [B, K, d]          posterior mean of pair p
    ("latent", p, "log_var")  float [B, K, d]          clipped log-variance of pair p
    ("latent", p, "scale")    float [B, K, d]          σ = exp(log_var / 2) (posterior module)
    ("latent", p, "sample")   float [B, K, d]          a posterior draw (posterior module)
    ("latent", p, "log_prob") float [B, K, d]          its element-wise log-density
    ("latent", p, "code")     int64 [B, K]             VQ code indices of pair p (quantizing
                                                       variants only)
    ("latent", p, "vq_loss")  float [B]                VQ codebook + commitment loss of pair p
    ("recon", p)              float [B, C, H, W]       decoder output for forward pair p

with ``p`` in :data:`PAIRS`; forward pairs are :data:`FORWARD_PAIRS`.

Policy (MetaWorld / LIBERO transfer)::

    ("observation", "image", <view>)  uint8 [.., 3, H, W]
    ("observation", "state")          float [.., S]
    language_instruction              str (non-tensor)
    action                            float [.., A]
    ("vla_action", "chunk")           float [.., H, A]
    action_is_pad                     bool  [.., H]
    ("latent_target", <view>)         float [.., H, K, d]
    ("frame_window", <view>)          uint8 [.., H+1, 3, H_img, W_img]   frames T … T+H
    ("vla_action", "latent", <view>)  float [.., H, K, d]   generated latent-mean chunk

Privileged env observations (what the scripted experts read)::

    ("observation", "full_state")             float [.., 39]   MetaWorld's full observation
    ("observation", "object_state")           float [.., D]    robosuite's object-state
    ("observation", "object_pose", <name>)    float [.., 7]    LIBERO body pose, pos + quat xyzw
    ("observation", "object_grasped", <name>) bool  [.., 1]    LIBERO: both fingers touch it
"""

from __future__ import annotations

from torchrl.data.vla.schema import (
    ACTION_CHUNK_KEY,
    ACTION_IS_PAD_KEY,
    ACTION_KEY,
    IMAGE_KEY,
    INSTRUCTION_KEY,
    STATE_KEY,
)

__all__ = [
    "ACTION_CHUNK_KEY",
    "ACTION_IS_PAD_KEY",
    "ACTION_KEY",
    "EPISODE_KEY",
    "FORWARD_PAIRS",
    "FRAME_WINDOW_KEY",
    "FULL_STATE_KEY",
    "GAP_KEY",
    "IMAGE_KEY",
    "INDEX_KEY",
    "INSTRUCTION_KEY",
    "LATENT_KEY",
    "LATENT_TARGET_KEY",
    "OBJECT_GRASPED_KEY",
    "OBJECT_POSE_KEY",
    "OBJECT_STATE_KEY",
    "PAIRS",
    "PAIR_FRAMES",
    "PIXELS_KEY",
    "RECON_KEY",
    "STATE_KEY",
    "SUCCESS_KEY",
    "VIEW_KEY",
    "code_key",
    "frame_window_key",
    "generated_latent_key",
    "image_key",
    "latent_target_key",
    "loc_key",
    "log_prob_key",
    "log_var_key",
    "recon_key",
    "sample_key",
    "scale_key",
    "vq_loss_key",
]

#: Triplet frames ``[B, 3, C, H, W]``.
PIXELS_KEY = "pixels"
#: Episode id ``[B]``.
EPISODE_KEY = "episode"
#: Frame index of the first triplet frame ``[B]``. Not ``"index"``: that is the key under which
#: :class:`~torchrl.data.TensorDictReplayBuffer` writes the storage index of each sampled item
#: (which its priority updates read back), so a triplet stored in such a buffer keeps both.
INDEX_KEY = "frame_index"
#: Frame gap k ``[B]``.
GAP_KEY = "gap"
#: Index into the triplet sampler's ``cameras`` of the camera each triplet comes from, int64
#: ``[B]``.
VIEW_KEY = "view"
#: Success flag of an env step ``[.., 1]``.
SUCCESS_KEY = "success"
#: Root of the per-pair posteriors.
LATENT_KEY = "latent"
#: Root of the per-pair reconstructions.
RECON_KEY = "recon"
#: Root of the per-view latent-mean targets of the policy.
LATENT_TARGET_KEY = "latent_target"
#: Root of the per-view frame windows ``[B, H+1, 3, H, W]``.
FRAME_WINDOW_KEY = "frame_window"
#: Full 39-dim MetaWorld observation ``float32 [.., 39]`` (hand, gripper, objects, previous
#: frame, goal): what the scripted experts read.
FULL_STATE_KEY: tuple[str, str] = ("observation", "full_state")
#: Privileged object state ``float32 [.., D]`` (robosuite's ``object-state``; Lift: cube position
#: [3], cube quaternion xyzw [4], gripper-to-cube vector [3]).
OBJECT_STATE_KEY: tuple[str, str] = ("observation", "object_state")
#: LIBERO's privileged keys (``privileged=True``): ``(*OBJECT_POSE_KEY, <name>)`` ``float32
#: [.., 7]`` for every object, fixture and region site, ``(*OBJECT_GRASPED_KEY, <name>)``
#: ``bool [.., 1]`` for every movable object.
OBJECT_POSE_KEY: tuple[str, str] = ("observation", "object_pose")
OBJECT_GRASPED_KEY: tuple[str, str] = ("observation", "object_grasped")

#: The four encoded pairs of a triplet, as (source, target) frame slots.
PAIR_FRAMES: dict[str, tuple[int, int]] = {"ab": (0, 1), "bc": (1, 2), "ac": (0, 2), "ba": (1, 0)}
#: All pairs, in encoding order.
PAIRS: tuple[str, ...] = tuple(PAIR_FRAMES)
#: The pairs whose target is reconstructed and regularised by the prior.
FORWARD_PAIRS: tuple[str, ...] = ("ab", "bc", "ac")


def loc_key(pair: str) -> tuple[str, str, str]:
    """``("latent", pair, "loc")``: posterior mean ``[B, K, d]``."""
    return (LATENT_KEY, pair, "loc")


def log_var_key(pair: str) -> tuple[str, str, str]:
    """``("latent", pair, "log_var")``: clipped log-variance ``[B, K, d]``."""
    return (LATENT_KEY, pair, "log_var")


def scale_key(pair: str) -> tuple[str, str, str]:
    """``("latent", pair, "scale")``: posterior standard deviation σ = exp(ℓ / 2) ``[B, K, d]``."""
    return (LATENT_KEY, pair, "scale")


def sample_key(pair: str) -> tuple[str, str, str]:
    """``("latent", pair, "sample")``: a draw from the posterior of ``pair`` ``[B, K, d]``."""
    return (LATENT_KEY, pair, "sample")


def log_prob_key(pair: str) -> tuple[str, str, str]:
    """``("latent", pair, "log_prob")``: element-wise log-density of the sample ``[B, K, d]``."""
    return (LATENT_KEY, pair, "log_prob")


def code_key(pair: str) -> tuple[str, str, str]:
    """``("latent", pair, "code")``: VQ code indices ``int64 [B, K]`` (quantizing variants)."""
    return (LATENT_KEY, pair, "code")


def vq_loss_key(pair: str) -> tuple[str, str, str]:
    """``("latent", pair, "vq_loss")``: VQ codebook + commitment loss ``[B]``."""
    return (LATENT_KEY, pair, "vq_loss")


def recon_key(pair: str) -> tuple[str, str]:
    """``("recon", pair)``: reconstruction of the pair's target ``[B, C, H, W]``."""
    return (RECON_KEY, pair)


def image_key(view: str) -> tuple[str, str, str]:
    """``("observation", "image", view)``: camera frame ``uint8 [.., 3, H, W]``."""
    return (*IMAGE_KEY, view)


def latent_target_key(view: str) -> tuple[str, str]:
    """``("latent_target", view)``: per-view latent-mean chunk ``[.., H, K, d]``."""
    return (LATENT_TARGET_KEY, view)


def frame_window_key(view: str) -> tuple[str, str]:
    """``("frame_window", view)``: frames ``T … T+H`` of one view ``[B, H+1, 3, H, W]``."""
    return (FRAME_WINDOW_KEY, view)


def generated_latent_key(view: str) -> tuple[str, str, str]:
    """``("vla_action", "latent", view)``: the generated latent-mean chunk ``[.., H, K, d]``."""
    return (ACTION_CHUNK_KEY[0], "latent", view)
