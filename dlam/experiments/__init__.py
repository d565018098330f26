"""The experiments of ``docs/RESULTS.md`` as data: one config file each, and the runner.

``dlam/configs/experiment/<name>.yaml`` holds a section of the document (title, prose) and its
run definition (:class:`RunSpec`: the collection, pretraining, comparison, policy and benchmark
commands); :func:`plan` turns it into steps and :func:`execute` runs them, each recipe in its own
process (``dlam-experiment <name>``, :mod:`dlam.experiments.__main__`).
"""

from dlam.experiments.catalog import (
    EXPERIMENT_KINDS,
    Document,
    Experiment,
    experiment_folder,
    load_document,
    load_experiment,
    load_experiments,
)
from dlam.experiments.plan import (
    PRETRAIN_OPTIONS,
    Command,
    Link,
    Printout,
    Require,
    RunInfo,
    Step,
    plan,
    select,
)
from dlam.experiments.reuse import ReuseRefused, differences, link_run, saved_config_differences
from dlam.experiments.run_info import collect_run_info, write_run_info
from dlam.experiments.runner import StepFailed, child_environment, execute
from dlam.experiments.spec import RUN_INFO_WORDS, RunDefinition, RunSpec

__all__ = [
    "EXPERIMENT_KINDS",
    "PRETRAIN_OPTIONS",
    "RUN_INFO_WORDS",
    "Command",
    "Document",
    "Experiment",
    "Link",
    "Printout",
    "Require",
    "ReuseRefused",
    "RunDefinition",
    "RunInfo",
    "RunSpec",
    "Step",
    "StepFailed",
    "child_environment",
    "collect_run_info",
    "differences",
    "execute",
    "experiment_folder",
    "link_run",
    "load_document",
    "load_experiment",
    "load_experiments",
    "plan",
    "saved_config_differences",
    "select",
    "write_run_info",
]
