"""The paper end to end: every claim checked, with a verdict (``spacearm reproduce``)."""

from __future__ import annotations

from .output import format_verdicts, reproduce

__all__ = ["format_verdicts", "reproduce"]
