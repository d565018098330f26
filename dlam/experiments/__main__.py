"""``dlam-experiment``: run one experiment of ``docs/RESULTS.md`` from its config file.

Examples::

    dlam-experiment metaworld --dry-run         # every command, in order, nothing run
    dlam-experiment metaworld                   # run it (resumable: finished steps are skipped)
    dlam-experiment synthetic --seeds 0         # another seed list than the file's
    dlam-experiment metaworld_gripper_noisy_norm_3000_rel001 --only alam   # one run's jobs
    dlam-experiment metaworld_gripper_probes --only dlam_6000 dlam_3000    # a subset, no compare
    dlam-experiment synthetic_uncertainty_study --jobs 2   # two pretraining runs side by side
    dlam-experiment metaworld_mt10_transfer --seeds 2 --jobs 2   # one seed packed on 2 cores
    dlam-experiment metaworld_mt10_encoders --only dlam compare --threads 2   # one run, 2 threads

Run it from the checkout's root (the experiments' folders are relative to it); then
``python -m dlam.recipes.results`` regenerates ``docs/RESULTS.md``. On a 2-core CPU, two runs at
one thread each (``--jobs 2``) finish sooner than one after the other at two threads, but a lone
run is nearly twice as fast at two threads (``--threads 2``) as at one (AMD EPYC, AVX2: 3000
steps of the candidate protocol's dlam in 67 min at one thread, 36.5 min at two), so an odd run
out is best given both cores.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys

from dlam.experiments.catalog import load_experiment
from dlam.experiments.plan import plan, select
from dlam.experiments.runner import execute

__all__ = ["main"]


def main(argv: list[str] | None = None) -> None:
    """The ``dlam-experiment`` entry point."""
    parser = argparse.ArgumentParser(
        prog="dlam-experiment",
        description=__doc__.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="\n".join(__doc__.splitlines()[2:]),
    )
    parser.add_argument("name", help="the experiment (dlam/configs/experiment/<name>.yaml)")
    parser.add_argument("--dry-run", action="store_true", help="print the steps, run nothing")
    parser.add_argument(
        "--only",
        nargs="+",
        default=(),
        metavar="PART",
        help="run only the steps of these parts (collect, pretrain, compare, label, "
        "train_policy, evaluate_policy, bench), step names (seed0/dlam) or runs",
    )
    parser.add_argument("--seeds", nargs="+", type=int, help="the training seeds (run.seeds)")
    parser.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="runs side by side at --threads each (pretraining, labelling, policy training and "
        "evaluation, sharing --jobs times --threads cores: an evaluation takes its workers', a "
        "run waits for the runs it reads; default 1; each run's output goes to output.log in "
        "its folder)",
    )
    parser.add_argument(
        "--threads",
        type=int,
        default=1,
        help="CPU threads of each pretraining run, policy training and labelling (default 1; "
        "a policy evaluation's workers keep one each); --jobs times --threads may not exceed "
        "the CPU cores",
    )
    parser.add_argument(
        "--python", default=sys.executable, help="the interpreter of the recipes (default: this)"
    )
    args = parser.parse_args(argv)
    if args.jobs < 1 or args.threads < 1:
        parser.error(f"--jobs and --threads must be at least 1, got {args.jobs}, {args.threads}")
    cores = len(os.sched_getaffinity(0))
    if args.jobs * args.threads > cores:
        parser.error(
            f"--jobs {args.jobs} times --threads {args.threads} exceeds the {cores} CPU cores this "
            "process may use: more threads than cores spin and run several times slower"
        )
    overrides = {} if args.seeds is None else {"run.seeds": list(args.seeds)}
    try:
        name = load_experiment(args.name).made_by or args.name
        if name != args.name:
            print(f"[dlam-experiment] {args.name} is made by the run of {name}")
        experiment = load_experiment(name, overrides=overrides)
        if experiment.run is None:
            raise ValueError(f"{experiment.name} has no run definition")
        steps = select(plan(experiment.run, threads=args.threads), args.only)
    except ValueError as error:
        parser.error(str(error))
    if args.dry_run:
        for step in steps:
            print(f"[{step.name}] {step.describe()}")
        return
    # ``kill`` (SIGTERM) or SIGINT, even when started in the background where the shell ignores
    # SIGINT, stops the runs through the runner's cleanup: they are terminated and their
    # launches' seconds recorded (a resumed run's wall time then sums them)
    signal.signal(signal.SIGTERM, _exit_on_signal)
    signal.signal(signal.SIGINT, _exit_on_signal)
    execute(experiment.run, steps, python=args.python, jobs=args.jobs, threads=args.threads)


def _exit_on_signal(signum: int, frame: object) -> None:
    sys.exit(128 + signum)


if __name__ == "__main__":
    main()
