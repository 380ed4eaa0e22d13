"""Exceptions of the particle package (subclasses of built-ins, so ``except ValueError`` works)."""

from __future__ import annotations

__all__ = ["ConfigurationError", "OverlapError"]


class ConfigurationError(ValueError):
    """A particle configuration that the requested operation cannot handle."""


class OverlapError(ConfigurationError):
    """Two particle centres coincide (or are closer than an operation allows)."""
