"""The optional libraries of ``videoloop[survey]``."""

from __future__ import annotations

import importlib

from ..errors import EXIT_USAGE, VideoloopError

__all__ = ["SurveyExtraMissing", "require"]


class SurveyExtraMissing(VideoloopError):
    """A library of the ``survey`` extra is not installed (exit code 2)."""

    exit_code = EXIT_USAGE

    def __init__(self, missing: str):
        self.missing = missing
        super().__init__(
            f"videoloop survey needs {missing}, which is not installed: pip install 'videoloop[survey]'"
        )


def require(*modules: str) -> None:
    """Import each of ``modules`` or raise :class:`SurveyExtraMissing`."""
    for name in modules:
        try:
            importlib.import_module(name)
        except ImportError:
            raise SurveyExtraMissing(name) from None
