"""``report.json``: what a ``find`` run found, versioned, enough to export again.

The report names the source (path, size and a fingerprint, so a changed or
moved clip is noticed), the loop and its alternatives, the period and how it
was chosen, the usable runs, the per-frame track, the crop, the matte and
every parameter. Frame indices are 0-based source frames.

- :mod:`~videoloop.report.schema`: the typed :class:`Report` tree and its JSON form;
- :mod:`~videoloop.report.store`: :func:`load_report` / :func:`write_report`;
- :mod:`~videoloop.report.sources`: fingerprints and finding a moved source.

Reports are built by ``LoopResult.to_report()`` and ``MocapLoopResult.to_report()``.
"""

from .schema import (
    READABLE_VERSIONS,
    REPORT_VERSION,
    Candidate,
    CompoundFacts,
    GifFacts,
    MatteFacts,
    PeriodFacts,
    Report,
    ReportDamaged,
    SourceFacts,
    Thresholds,
    TrackColumns,
)
from .sources import check_source, is_pattern, relative_source, source_fingerprint
from .store import LoopReport, load_report, write_report

__all__ = [
    "REPORT_VERSION",
    "READABLE_VERSIONS",
    "Report",
    "ReportDamaged",
    "SourceFacts",
    "Candidate",
    "CompoundFacts",
    "PeriodFacts",
    "Thresholds",
    "TrackColumns",
    "MatteFacts",
    "GifFacts",
    "LoopReport",
    "load_report",
    "write_report",
    "check_source",
    "relative_source",
    "source_fingerprint",
    "is_pattern",
]
