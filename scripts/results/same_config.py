"""Whether a finished run was trained with the config a new run would use (for reuse_run).

    python scripts/results/same_config.py WANTED.yaml SAVED.yaml DEFAULTS.yaml

WANTED is the config the new run would resolve (``--cfg job`` with its overrides), SAVED the
finished run's ``.hydra/config.yaml`` and DEFAULTS the config with the same group choices but
no value overrides. ``output_dir`` is not compared. A key that SAVED lacks is a field added to
the code after that run: it matches only when WANTED keeps its default (fields are added with a
default that reproduces the old behaviour). Exits 0 when the configs match, else 1 with every
differing key on stderr.
"""

from __future__ import annotations

import sys
from typing import Any

from omegaconf import OmegaConf

IGNORED = frozenset({"output_dir"})
ABSENT = "<absent>"


def flatten(tree: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}}`` -> ``{"a.b": 1}``."""
    out: dict[str, Any] = {}
    for key, value in tree.items():
        if isinstance(value, dict):
            out.update(flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def differences(
    wanted: dict[str, Any], saved: dict[str, Any], defaults: dict[str, Any]
) -> list[str]:
    """One line per key (dotted) on which ``saved`` does not match ``wanted``."""
    wanted, saved, defaults = flatten(wanted), flatten(saved), flatten(defaults)
    lines = []
    for key in sorted((wanted.keys() | saved.keys()) - IGNORED):
        want = wanted.get(key, ABSENT)
        have = saved[key] if key in saved else defaults.get(key, ABSENT)
        if want == have:
            continue
        if key in saved:
            lines.append(f"{key}: wanted {want!r}, the saved run has {saved[key]!r}")
        else:
            lines.append(f"{key}: wanted {want!r}, the saved run predates it (default {have!r})")
    return lines


def main(argv: list[str]) -> int:
    if len(argv) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    wanted, saved, defaults = (OmegaConf.to_container(OmegaConf.load(p)) for p in argv)
    lines = differences(wanted, saved, defaults)
    for line in lines:
        print(line, file=sys.stderr)
    return 1 if lines else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
