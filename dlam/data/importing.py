"""Bookkeeping shared by the importers: skipped inputs and the import report."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

from dlam.data.dataset import EpisodeDataset, load_dataset
from dlam.data.writer import EpisodeDatasetWriter

__all__ = ["ImportReport", "finish_import"]

logger = logging.getLogger(__name__)


@dataclass
class ImportReport:
    """What an import wrote and what it skipped.

    Attributes:
        path (Path): the dataset directory written.
        imported (int): episodes added by this run.
        resumed (int): episodes already present from an interrupted run.
        skipped (list of (str, str)): ``(source, reason)`` of every input left out.
    """

    path: Path
    imported: int = 0
    resumed: int = 0
    skipped: list[tuple[str, str]] = field(default_factory=list)

    def skip(self, source: str, reason: str) -> None:
        """Records and logs one input left out."""
        self.skipped.append((source, reason))
        logger.warning("Skipping %s: %s", source, reason)

    def summary(self) -> str:
        """One line: counts of imported, resumed and skipped inputs."""
        return (
            f"{self.path}: imported {self.imported} episodes"
            + (f" (+{self.resumed} from an earlier run)" if self.resumed else "")
            + f", skipped {len(self.skipped)} inputs"
        )

    def log_summary(self) -> None:
        """Logs :meth:`summary`, at warning level when something was skipped."""
        level = logging.WARNING if self.skipped else logging.INFO
        logger.log(level, "%s", self.summary())
        for source, reason in self.skipped:
            logger.log(level, "  skipped %s: %s", source, reason)

    @property
    def dataset(self) -> EpisodeDataset:
        """The written dataset."""
        return load_dataset(self.path)


def finish_import(writer: EpisodeDatasetWriter | None, report: ImportReport, source: str) -> None:
    """Closes the writer of an import (recording the skipped inputs) and logs the summary.

    Raises:
        ValueError: nothing could be imported; the message lists the skipped inputs.
    """
    if writer is None or not writer.episodes:
        if writer is not None:
            writer.abort("an import with no readable input")
        reasons = "; ".join(f"{s}: {r}" for s, r in report.skipped[:5])
        raise ValueError(
            f"Nothing imported from {source}: all {len(report.skipped)} inputs were skipped"
            + (f" ({reasons}{' ...' if len(report.skipped) > 5 else ''})." if reasons else ".")
        )
    writer.info["skipped"] = [list(item) for item in report.skipped]
    writer.close()
    report.log_summary()
