"""Logger factory, CSV truncation, the metric meter and the config-group factories."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf

from dlam.recipes import CONFIG_DIR
from dlam.training import (
    MetricMeter,
    TrainerConfig,
    make_logger,
    read_csv_scalars,
    split_model_group,
    truncate_csv_scalars,
)


class TestLogging:
    def test_csv_logger_and_truncation(self, tmp_path):
        logger = make_logger("csv", log_dir=tmp_path)
        for step in range(1, 6):
            logger.log_metrics({"train/loss": step / 10, "perf/steps_per_s": 3.0}, step=step)
        truncate_csv_scalars(tmp_path, "logs", 3)
        curves = read_csv_scalars(tmp_path)
        assert curves["train/loss"] == {1: 0.1, 2: 0.2, 3: 0.3}
        assert set(curves) == {"train/loss", "perf/steps_per_s"}

    def test_none_and_unknown(self, tmp_path):
        assert make_logger("none", log_dir=tmp_path) is None
        with pytest.raises(ValueError, match="expected one of"):
            make_logger("mlflow", log_dir=tmp_path)

    @pytest.mark.parametrize(
        ("backend", "package"), [("tensorboard", "tensorboard"), ("wandb", "wandb")]
    )
    def test_missing_package_hint(self, backend, package, tmp_path):
        if importlib.util.find_spec(package) is not None:
            pytest.skip(f"{package} is installed")
        with pytest.raises(ImportError, match=f"pip install {package}"):
            make_logger(backend, log_dir=tmp_path)


class TestMetricMeter:
    def test_means_and_state(self):
        meter = MetricMeter()
        meter.update({"a": torch.tensor(1.0), "b": torch.tensor(4.0)})
        other = MetricMeter()
        other.load_state_dict(meter.state_dict())
        for m in (meter, other):
            m.update({"a": torch.tensor(3.0), "b": torch.tensor(0.0)})
            assert m.compute() == {"a": 2.0, "b": 2.0}
        with pytest.raises(ValueError, match="metric names changed"):
            meter.update({"a": torch.tensor(1.0)})


class TestConfigFactories:
    def test_trainer_config(self):
        assert TrainerConfig.from_dict({"steps": 5}).steps == 5
        with pytest.raises(ValueError, match=r"unknown trainer options \['stpes'\]"):
            TrainerConfig.from_dict({"stpes": 5})
        with pytest.raises(ValueError, match="precision"):
            TrainerConfig(precision="fp16")

    def test_every_model_config_takes_the_relation_weights(self):
        # so that one override (e.g. model.comp_coef=0.01) reaches all six variants
        configs = sorted((Path(CONFIG_DIR) / "model").glob("*.yaml"))
        assert len(configs) == 6
        for path in configs:
            _, options = split_model_group(OmegaConf.to_container(OmegaConf.load(path)))
            assert {"comp_coef", "rev_coef"} <= set(options), path.name

    def test_model_group(self):
        assert split_model_group({"variant": "alam", "comp_coef": 0.1}) == (
            "alam",
            {"comp_coef": 0.1},
        )
        with pytest.raises(ValueError, match="unknown model .loss. options"):
            split_model_group({"variant": "dlam", "kl_coef": 1.0})
        with pytest.raises(ValueError, match="unknown variant"):
            split_model_group({"variant": "vae"})
        # the trainer backpropagates the scalar loss and keeps no target networks
        for option in ("reduction", "delay_encoder"):
            with pytest.raises(ValueError, match="unknown model .loss. options"):
                split_model_group({"variant": "dlam", option: "none"})
