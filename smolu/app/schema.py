"""The vocabulary of study files shared by :mod:`smolu.app.study` and the per-model adapters
(:mod:`smolu.app.adapters`): one schema key (:class:`Key`), the errors of a study, and the sentinels."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

__all__ = ["Key", "StudyError", "NotAvailableError", "REQUIRED", "INF", "key"]

#: default of a key that the study must give
REQUIRED = object()
INF = math.inf


class StudyError(ValueError):
    """A study file that cannot run: unknown key, wrong type or unphysical value (message names the key)."""


class NotAvailableError(RuntimeError):
    """A feature that the study asks for is not available yet (exit code 2 in the CLI)."""


@dataclasses.dataclass(frozen=True)
class Key:
    """One key of the schema: ``kind`` in float, int, bool, str, floats, ints, bools; ``length`` of arrays
    (int or a dict by model); open/closed bounds ``gt/ge/lt/le``; ``choices``; ``models`` that use it;
    ``default`` (a value, a dict by model, or REQUIRED)."""

    kind: str
    doc: str
    default: Any = None
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: tuple | None = None
    length: Any = None
    models: tuple | None = None


def key(kind, doc, default=None, **kw) -> Key:
    """Shorthand for :class:`Key`."""
    return Key(kind, doc, default, **kw)
