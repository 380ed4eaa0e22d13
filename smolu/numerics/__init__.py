"""Numerics every continuum model shares: finite volumes (:mod:`.fv`) and the solvers (:mod:`.solvers`: fixed
points, stepping to an exact end time, explicit and IMEX Euler, GMRES, sparse direct steady states)."""
