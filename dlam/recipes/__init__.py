"""Hydra entry points: collect, pretrain, evaluate, compare, demo, label, train_policy,
evaluate_policy."""

from pathlib import Path

#: The repository's top-level ``configs/`` directory, which every recipe's ``@hydra.main`` reads.
CONFIG_PATH = str(Path(__file__).resolve().parents[2] / "configs")
