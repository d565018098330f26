"""An experiment's steps, in the order they run (:func:`plan`), from its run definition.

Each step names a ``part`` (``run_info``, ``require``, ``collect``, ``pretrain``, ``compare``,
``label``, ``train_policy``, ``evaluate_policy``, ``bench``), a ``name`` unique in the plan
(``collect``, ``seed0/dlam``, ``seed0/compare``, ``labels/dlam``, ``seed0/dlam/train``,
``seed0/dlam/eval``, the printout's name) and the ``run`` it belongs to (a run or policy name), the
three things ``--only`` selects by. The layout on disk is that of :mod:`dlam.experiments.spec`.
"""

from __future__ import annotations

import re
import shlex
from collections.abc import Sequence
from dataclasses import dataclass, field

from dlam.experiments.spec import RunSpec

__all__ = [
    "PRETRAIN_OPTIONS",
    "Command",
    "Link",
    "Printout",
    "Require",
    "RunInfo",
    "Step",
    "labels_folder",
    "plan",
    "select",
]

#: What the runner adds to every pretraining run after the seed and its thread count
#: (``trainer.num_threads``, :func:`plan`'s ``threads``): a checkpoint every 250 steps, a log line
#: every 50, no progress bar (``run_overrides`` come after and win).
PRETRAIN_OPTIONS = (
    "trainer.checkpoint_every=250",
    "trainer.log_every=50",
    "trainer.progress=false",
)
_RECIPES = "dlam.recipes"
_PLACEHOLDER = re.compile(r"\{(\w+)\}")


@dataclass(frozen=True)
class Command:
    """A recipe run as its own process, skipped when ``<directory>/done`` exists.

    Attributes:
        part (str): the kind of step (the recipe's name).
        name (str): the step's name in the plan.
        run (str, optional): the run or policy it belongs to.
        module (str): the module run with ``python -m``.
        args (tuple of str): its command-line arguments.
        directory (str): the folder of its ``done`` and ``wall_s`` files.
        requires (tuple of str): folders of runs it reads that another experiment makes, each
            of which must hold ``done`` when it launches (a labelling's encoder: a run still
            training would label from whatever checkpoint it had reached).
        reads (tuple of str): folders of runs it reads (a labelling its encoder, a training its
            labels, an evaluation its checkpoint, a comparison its runs): run side by side with
            the steps making them, it waits for them.
        cores (int): the CPU cores it keeps busy: its threads, or an evaluation's workers (one, in
            process, for none; one thread each). Defaults to 1.
    """

    part: str
    name: str
    run: str | None
    module: str
    args: tuple[str, ...]
    directory: str
    requires: tuple[str, ...] = ()
    reads: tuple[str, ...] = ()
    cores: int = 1

    def describe(self) -> str:
        """The command line, as a dry run prints it."""
        return shlex.join(["python", "-m", self.module, *self.args])


@dataclass(frozen=True)
class Link:
    """A run taken from an identical finished one (:func:`dlam.experiments.reuse.link_run`).

    Attributes:
        name (str): the step's name (``seed<s>/<run>``, ``seed<s>/<policy>/train``).
        run (str): the run or policy.
        directory (str): the link to make.
        source (str): the finished run it points to.
        args (tuple of str): the overrides the run would be made with.
        part (str): ``pretrain``, ``train_policy`` or ``evaluate_policy``.
        module (str): the recipe whose resolved config the finished run's must equal.
        paths (tuple of str): keys compared as paths, through links (an evaluation's
            ``checkpoint``).
        existing (bool): ``directory`` is already ``source`` through an earlier link (an
            evaluation inside a linked policy's folder): checked, not linked.
    """

    name: str
    run: str
    directory: str
    source: str
    args: tuple[str, ...]
    part: str = "pretrain"
    module: str = f"{_RECIPES}.pretrain"
    paths: tuple[str, ...] = ()
    existing: bool = False

    def describe(self) -> str:
        """The link and the command whose config the finished run's must equal."""
        command = shlex.join(["python", "-m", self.module, *self.args])
        if self.existing:
            return f"reuse {self.directory} = {self.source} (its config must be that of: {command})"
        return f"link {self.directory} -> {self.source} (its config must be that of: {command})"


@dataclass(frozen=True)
class Require:
    """A finished run the experiment reads but does not make (``<directory>/done`` must exist).

    Attributes:
        name (str): the run's name in the experiment.
        directory (str): its folder.
    """

    name: str
    directory: str
    part: str = "require"
    run: str | None = None

    def describe(self) -> str:
        """What is checked."""
        return f"require {self.directory}/done"


@dataclass(frozen=True)
class RunInfo:
    """``run_info.json`` (:func:`dlam.experiments.run_info.write_run_info`) and its copies.

    Attributes:
        path (str): the file.
        settings (dict): its ``settings``.
        copies (tuple of str): further files that get the same contents.
    """

    path: str
    settings: dict[str, str] = field(hash=False)
    copies: tuple[str, ...] = ()
    part: str = "run_info"
    name: str = "run_info"
    run: str | None = None

    def describe(self) -> str:
        """The file, its copies and settings."""
        copies = "".join(f", copied to {c}" for c in self.copies)
        return f"run_info {self.path}{copies}: {self.settings}"


@dataclass(frozen=True)
class Printout:
    """A command whose printout goes to ``path`` (first line the command); never skipped.

    Attributes:
        name (str): the printout's name.
        args (tuple of str): the ``python -m <module>`` arguments.
        path (str): the file.
        part (str): ``bench`` or ``printouts`` (what ``--only`` selects).
        module (str): the module run (``dlam.bench`` for a benchmark printout).
    """

    name: str
    args: tuple[str, ...]
    path: str
    part: str = "bench"
    run: str | None = None
    module: str = "dlam.bench"

    @property
    def first_line(self) -> str:
        """The command as the printout's first line names it."""
        return " ".join(["python", "-m", self.module, *self.args])

    def describe(self) -> str:
        """The command and its file."""
        return f"{shlex.join(['python', '-m', self.module, *self.args])} > {self.path}"


Step = Command | Link | Require | RunInfo | Printout


def _words(spec: RunSpec) -> dict[str, str]:
    """The ``run_info`` placeholders' values (:data:`dlam.experiments.spec.RUN_INFO_WORDS`)."""
    runs = "".join(
        " ".join([name, str(run.variant or run.path), *run.overrides]) + "; "
        for name, run in spec.runs.items()
    )
    return {
        "seeds": " ".join(str(s) for s in spec.seeds),
        "variants": " ".join(spec.runs),
        "runs": runs,
        "policies": " ".join(spec.policies),
        "collect": " ".join(spec.collect or ()),
        "pretrain": " ".join(spec.pretrain),
        "compare": " ".join(spec.compare or ()),
        "policy_label": " ".join(spec.policy_label),
        "policy_train": " ".join(spec.policy_train),
        "policy_evaluate": " ".join(spec.policy_evaluate),
        "links": " ".join(f"{k}={v}" for k, v in spec.links.items()),
        "encoder_seed": "" if spec.encoder_seed is None else str(spec.encoder_seed),
        "policy_links": " ".join(f"{k}={v}" for k, v in spec.policy_links.items()),
    }


def _pretrain_args(
    spec: RunSpec, name: str, seed: int, directory: str, threads: int
) -> tuple[str, ...]:
    run = spec.runs[name]
    return (
        f"model={run.variant}",
        *spec.pretrain,
        f"trainer.seed={seed}",
        f"trainer.num_threads={threads}",
        *PRETRAIN_OPTIONS,
        *spec.run_overrides,
        *run.overrides,
        f"output_dir={directory}",
        "resume=true",
    )


def _pretraining(spec: RunSpec, threads: int) -> list[Step]:
    """Per seed: every run (trained or linked), then the comparison."""
    steps: list[Step] = []
    for seed in spec.seeds:
        checkpoints = []
        for name, run in spec.runs.items():
            directory = run.path or f"{spec.output}/seed{seed}/{name}"
            checkpoints.append(directory)
            if run.path is not None:
                continue
            key = f"seed{seed}/{name}"
            args = _pretrain_args(spec, name, seed, directory, threads)
            if key in spec.links:
                steps.append(Link(key, name, directory, spec.links[key], args))
            else:
                steps.append(
                    Command(
                        "pretrain",
                        key,
                        name,
                        f"{_RECIPES}.pretrain",
                        args,
                        directory,
                        cores=threads,
                    )
                )
        if spec.compare is None:
            continue
        first = "true" if seed == spec.seeds[0] else "false"
        options = tuple(o.replace("{first_seed}", first) for o in spec.compare_options)
        directory = f"{spec.output}/seed{seed}/compare"
        args = (
            f"checkpoints=[{','.join(checkpoints)}]",
            f"names=[{','.join(spec.runs)}]",
            *spec.compare,
            *options,
            f"output_dir={directory}",
        )
        steps.append(
            Command(
                "compare",
                f"seed{seed}/compare",
                None,
                f"{_RECIPES}.compare",
                args,
                directory,
                reads=tuple(checkpoints),
            )
        )
    return steps


def labels_folder(trained_root: str, policy: str, encoder_seed: int) -> str:
    """Where the encoders of ``encoder_seed`` label ``policy``'s latents: ``labels/<policy>`` for
    seed 0 (the layout of the single-seed records), ``labels/seed<e>/<policy>`` for another seed,
    so that labels of different encoders never share a folder (a labelling is skipped when its
    folder is done)."""
    if encoder_seed == 0:
        return f"{trained_root}/labels/{policy}"
    return f"{trained_root}/labels/seed{encoder_seed}/{policy}"


def _policies(spec: RunSpec, threads: int) -> list[Step]:
    """The encoders' labels (joint policies, once per encoder), then every seed's and policy's
    training (or a checked link to a finished policy run, ``policy_links``), then every
    evaluation: the trainings are consecutive, so that ``--jobs`` runs them side by side."""
    root = spec.policy_output or spec.output
    trained_root = spec.trained_root or root
    pretrained = spec.pretrained or spec.output
    steps: list[Step] = []
    trainings: list[Step] = []
    evaluations: list[Step] = []
    labelled: set[str] = set()
    for seed in spec.seeds:
        for policy in spec.policies:
            trained = f"{trained_root}/seed{seed}/{policy}"
            if policy == "action_only":
                latent: tuple[str, ...] = ("policy=action_only",)
                reads: tuple[str, ...] = ()
            else:
                encoder_seed = seed if spec.encoder_seed is None else spec.encoder_seed
                labels = labels_folder(trained_root, policy, encoder_seed)
                args = (
                    f"checkpoint={pretrained}/seed{encoder_seed}/{policy}",
                    f"data_path={spec.policy_data}",
                    f"labels_path={labels}/latents",
                    *spec.policy_label,
                    f"num_threads={threads}",
                    "progress=false",
                )
                name = labels.removeprefix(f"{trained_root}/")
                if labels not in labelled:
                    labelled.add(labels)
                    encoder = f"{pretrained}/seed{encoder_seed}/{policy}"
                    steps.append(
                        Command(
                            "label",
                            name,
                            policy,
                            f"{_RECIPES}.label",
                            args,
                            labels,
                            requires=(encoder,),
                            reads=(encoder,),
                            cores=threads,
                        )
                    )
                latent = ("policy=dlam", f"policy.name={policy}", f"labels_path={labels}/latents")
                reads = (labels,)
            args = (
                *latent,
                *spec.policy_train,
                f"trainer.seed={seed}",
                f"trainer.num_threads={threads}",
                "trainer.checkpoint_every=500",
                "trainer.progress=false",
                f"output_dir={trained}",
                "resume=true",
            )
            name = f"seed{seed}/{policy}"
            module = f"{_RECIPES}.train_policy"
            source = spec.policy_links.get(name)
            if source is None:
                trainings.append(
                    Command(
                        "train_policy",
                        f"{name}/train",
                        policy,
                        module,
                        args,
                        trained,
                        reads=reads,
                        cores=threads,
                    )
                )
            else:
                trainings.append(
                    Link(f"{name}/train", policy, trained, source, args, "train_policy", module)
                )
            evaluation = f"{root}/seed{seed}/{policy}/eval"
            args = (
                f"checkpoint={trained}",
                *spec.policy_evaluate,
                f"num_workers={spec.workers}",
                "num_threads=1",
                "progress=false",
                "num_videos=1",
                f"output_dir={evaluation}",
            )
            module = f"{_RECIPES}.evaluate_policy"
            if source is not None and evaluation == f"{trained}/eval":
                # inside the linked folder: the finished run's evaluation, checked
                evaluations.append(
                    Link(
                        f"{name}/eval",
                        policy,
                        evaluation,
                        f"{source}/eval",
                        args,
                        "evaluate_policy",
                        module,
                        paths=("checkpoint",),
                        existing=True,
                    )
                )
            else:
                evaluations.append(
                    Command(
                        "evaluate_policy",
                        f"{name}/eval",
                        policy,
                        module,
                        args,
                        evaluation,
                        reads=(trained,),
                        cores=max(spec.workers, 1),  # num_workers=0: in this one process
                    )
                )
    return steps + trainings + evaluations


def plan(spec: RunSpec, *, cpu_kind: str | None = None, threads: int = 1) -> list[Step]:
    """Every step of a run definition, in the order they run.

    Args:
        spec (RunSpec): the run definition.

    Keyword Args:
        cpu_kind (str, optional): the folder of benchmark printouts under ``output``; defaults to
            :func:`dlam.bench.timing.cpu_kind` of this machine (asked only when there are
            printouts).
        threads (int): the CPU threads of each pretraining run, policy training and labelling
            (default 1); a policy evaluation's workers (``num_workers`` processes) keep one
            each.

    Returns:
        list of steps: :class:`Require` for every finished run compared in place, then
        :class:`RunInfo`, the collection, the pretraining runs and comparisons per seed, the
        policies per seed, the benchmark printouts and the other printouts.
    """
    steps: list[Step] = [
        Require(name, run.path) for name, run in spec.runs.items() if run.path is not None
    ]
    if spec.run_info is not None:
        words = _words(spec)
        settings = {
            key: _PLACEHOLDER.sub(lambda m: words[m.group(1)], value)
            for key, value in spec.run_info.items()
        }
        copies = ()
        if spec.policy_output is not None and spec.policy_output != spec.output:
            copies = (f"{spec.policy_output}/run_info.json",)
        steps.append(RunInfo(f"{spec.output}/run_info.json", settings, copies))
    if spec.collect is not None:
        args = (*spec.collect, "progress=false")
        directory = f"{spec.output}/collect"
        steps.append(Command("collect", "collect", None, f"{_RECIPES}.collect", args, directory))
    if threads < 1:
        raise ValueError(f"threads must be at least 1, got {threads}")
    steps.extend(_pretraining(spec, threads))
    steps.extend(_policies(spec, threads))
    if spec.bench:
        if cpu_kind is None:
            from dlam.bench.timing import cpu_kind as this_cpu_kind

            cpu_kind = this_cpu_kind()
        for name, words in spec.bench.items():
            path = f"{spec.output}/{cpu_kind}/{name}.txt"
            steps.append(Printout(name, tuple(shlex.split(words)), path))
    for name, words in spec.printouts.items():
        module, *args = shlex.split(words)
        path = f"{spec.output}/{name}.txt"
        steps.append(Printout(name, tuple(args), path, part="printouts", module=module))
    return steps


def select(steps: Sequence[Step], only: Sequence[str]) -> list[Step]:
    """The steps ``only`` names by part, name or run (all when ``only`` is empty); ``run_info``
    and ``require`` steps are always kept.

    Raises:
        ValueError: a word of ``only`` selects nothing (the message lists the choices).
    """
    if not only:
        return list(steps)
    always = ("run_info", "require")
    choices = {w for s in steps for w in (s.part, s.name, s.run) if w and s.part not in always}
    unknown = sorted(set(only) - choices)
    if unknown:
        raise ValueError(f"--only {unknown} selects no step; valid choices: {sorted(choices)}")
    wanted = set(only)
    return [s for s in steps if s.part in always or {s.part, s.name, s.run} & wanted]
