"""Continuum models of the one-body Smoluchowski equation, one module each (see :mod:`smolu.models.base`)."""
