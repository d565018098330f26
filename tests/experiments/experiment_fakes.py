"""A fake interpreter for the runner's tests: it records each call and runs nothing."""

from __future__ import annotations

import json
import sys
from pathlib import Path

#: A benchmark experiment of two printouts.
BENCH = """\
name: bench
kind: bench
title: T
description: D
cpu_kinds: {}
run:
  output: runs/bench
  bench:
    one: pretrain-step --threads 1 --steps 2
    two: policy --repeats 3
"""

FAKE = '''#!{python}
"""Records argv (and the thread setting) to $FAKE_LOG; ``--cfg job`` prints the overrides as a
config tree (value overrides nested by their dots, group choices under ``groups``); exits 3 when
$FAKE_FAIL is one of the arguments; with $FAKE_SLEEP set, writes its pid to that file and sleeps
a minute. With $FAKE_MEET set, a pretraining call marks its start in that folder and waits (at
most $FAKE_MEET_TIMEOUT s, then exits 4) until two calls have started: it succeeds only when run
side by side with another. With $FAKE_SPAN set, a labelling, policy training or evaluation sleeps
$FAKE_SPAN_S seconds (default 0.3) and appends its argv, start and end (epoch seconds) to that
file."""
import json, os, sys, time

args = sys.argv[1:]
with open(os.environ["FAKE_LOG"], "a") as log:
    log.write(json.dumps({{"argv": args, "threads": os.environ.get("OMP_NUM_THREADS")}}) + "\\n")
if args[-2:] == ["--cfg", "job"]:
    tree = {{"groups": {{}}}}
    for override in args[2:-2]:
        key, _, value = override.partition("=")
        if "." not in key:
            tree["groups"][key] = value
            continue
        node = tree
        *parents, leaf = key.split(".")
        for parent in parents:
            node = node.setdefault(parent, {{}})
        node[leaf] = value
    print(json.dumps(tree))
elif os.environ.get("FAKE_FAIL") in args:
    sys.exit(3)
elif os.environ.get("FAKE_SPAN") and args[1] in (
    "dlam.recipes.label", "dlam.recipes.train_policy", "dlam.recipes.evaluate_policy"
):
    start = time.time()
    time.sleep(float(os.environ.get("FAKE_SPAN_S", "0.3")))
    with open(os.environ["FAKE_SPAN"], "a") as spans:
        spans.write(json.dumps({{"argv": args, "start": start, "end": time.time()}}) + "\\n")
elif os.environ.get("FAKE_SLEEP"):
    with open(os.environ["FAKE_SLEEP"], "w") as pid:
        pid.write(str(os.getpid()))
    time.sleep(60)
elif os.environ.get("FAKE_MEET") and "dlam.recipes.pretrain" in args:
    meet = os.environ["FAKE_MEET"]
    open(os.path.join(meet, str(os.getpid())), "w").close()
    deadline = time.monotonic() + float(os.environ.get("FAKE_MEET_TIMEOUT", "20"))
    while len(os.listdir(meet)) < 2:
        if time.monotonic() > deadline:
            print("nobody came")
            sys.exit(4)
        time.sleep(0.05)
    print("met")
elif args[:2] == ["-m", "dlam.bench"]:
    print("a printout line")
    print("last=" + args[2])
'''


def fake_python(folder: Path) -> tuple[str, Path]:
    """Write the fake interpreter into ``folder``; returns its path and its log file."""
    path = folder / "fake_python"
    path.write_text(FAKE.format(python=sys.executable))
    path.chmod(0o755)
    return str(path), folder / "calls.jsonl"


def calls(log: Path) -> list[dict]:
    """Every recorded call, oldest first (``[]`` before the first)."""
    if not log.is_file():
        return []
    return [json.loads(line) for line in log.read_text().splitlines()]
