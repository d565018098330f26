"""Hydra entry points: collect, pretrain, evaluate, compare, demo, label, train_policy,
evaluate_policy, results.

Every recipe reads its config from the package (``dlam/configs``, found through package
resources), so an installed wheel runs them from any directory.
"""

from importlib.resources import files

#: Hydra's search-path entry for the packaged configs (``@hydra.main(config_path=...)``).
CONFIG_PATH = "pkg://dlam.configs"
#: The packaged configs as a directory (``hydra.initialize_config_dir``, reading YAML directly).
CONFIG_DIR = str(files("dlam.configs"))
