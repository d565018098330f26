"""``python -m dlam.data.lerobot export|import SRC DST [options]``."""

from __future__ import annotations

import argparse
import logging
from collections.abc import Sequence
from pathlib import Path

from dlam.data.lerobot.reader import _read_info, import_lerobot
from dlam.data.lerobot.writer import EXPORT_CODECS, LEROBOT_EXPORT_VERSION, export_lerobot

__all__ = ["main"]


def _default_resolution(src: Path) -> tuple[int, int]:
    """The frame size of the first video feature of a LeRobot dataset (``[H, W, 3]``)."""
    for feature in _read_info(src).get("features", {}).values():
        if feature.get("dtype") == "video":
            shape = feature["shape"]
            # v2.0 datasets record [3, H, W], later ones [H, W, 3]
            return (shape[1], shape[2]) if shape[0] == 3 else (shape[0], shape[1])
    raise ValueError(f"{src} has no video features.")


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m dlam.data.lerobot export|import SRC DST [options]`` (see the module docstring).

    Returns:
        The exit status (0).
    """
    parser = argparse.ArgumentParser(
        prog="python -m dlam.data.lerobot",
        description="Export a dlam episode dataset to a local LeRobot v2.1 dataset, or import "
        "a local LeRobot dataset (v2.x or v3.x) into a dlam dataset. Nothing is downloaded.",
    )
    commands = parser.add_subparsers(dest="command", required=True)
    export = commands.add_parser("export", help="dlam dataset -> LeRobot v2.1 folder")
    export.add_argument("src", help="a finished dlam episode dataset")
    export.add_argument("dst", help="the LeRobot dataset root to write")
    export.add_argument("--fps", type=float, default=None, help="default: the dataset's")
    export.add_argument("--codec", choices=sorted(EXPORT_CODECS), default="h264")
    export.add_argument("--overwrite", action="store_true")
    imp = commands.add_parser("import", help="LeRobot folder -> dlam dataset")
    imp.add_argument("src", help="the LeRobot dataset root (holding meta/info.json)")
    imp.add_argument("dst", help="the dlam dataset directory to write")
    imp.add_argument(
        "--resolution", type=int, nargs="+", default=None, help="H or H W; default: the video's"
    )
    imp.add_argument("--crop", choices=["center", "none"], default="center")
    imp.add_argument("--heldout-fraction", type=float, default=0.1)
    imp.add_argument("--split-seed", type=int, default=0)
    imp.add_argument("--overwrite", action="store_true")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    if args.command == "export":
        path = export_lerobot(
            args.src,
            args.dst,
            fps=args.fps,
            codec=args.codec,
            overwrite=args.overwrite,
            progress=True,
        )
        print(f"wrote LeRobot {LEROBOT_EXPORT_VERSION} dataset {path}")
        return 0
    resolution = args.resolution or _default_resolution(Path(args.src))
    report = import_lerobot(
        args.src,
        args.dst,
        resolution=tuple(resolution) if len(resolution) == 2 else int(resolution[0]),
        crop=args.crop,
        heldout_fraction=args.heldout_fraction,
        split_seed=args.split_seed,
        overwrite=args.overwrite,
        progress=True,
    )
    print(report.summary())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
