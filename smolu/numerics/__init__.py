"""Numerics every continuum model shares: finite volumes (:mod:`.fv`) and solvers."""
