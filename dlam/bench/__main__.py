"""Dispatcher of ``python -m dlam.bench <subcommand> [options]``.

Subcommands (each module is imported only when chosen)::

    env             MetaWorld step + render throughput, ours vs raw   (dlam.bench.env)
    libero-env      LIBERO step + render, ours vs raw, fast vs default (dlam.bench.libero_env)
    pretrain-step   one pretraining step's throughput                 (dlam.bench.pretrain_step)
    attention       math vs sdpa attention, fwd+bwd                   (dlam.bench.attention)
    policy          flow-policy chunk latency at batch 1              (dlam.bench.policy)

``python -m dlam.bench <subcommand> --help`` lists a subcommand's options.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

#: subcommand -> module whose ``main(argv)`` runs it
SUBCOMMANDS: dict[str, str] = {
    "env": "dlam.bench.env",
    "libero-env": "dlam.bench.libero_env",
    "pretrain-step": "dlam.bench.pretrain_step",
    "attention": "dlam.bench.attention",
    "policy": "dlam.bench.policy",
}


def main(argv: Sequence[str] | None = None) -> None:
    """Parses the subcommand and hands the remaining arguments to its ``main``."""
    parser = argparse.ArgumentParser(
        prog="python -m dlam.bench",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("subcommand", choices=sorted(SUBCOMMANDS))
    parser.add_argument("args", nargs=argparse.REMAINDER, help="options of the subcommand")
    parsed = parser.parse_args(sys.argv[1:] if argv is None else argv)
    importlib.import_module(SUBCOMMANDS[parsed.subcommand]).main(parsed.args)


if __name__ == "__main__":
    main()
