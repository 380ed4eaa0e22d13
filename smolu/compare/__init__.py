"""Particle ensembles against the continuum: one-body densities (:mod:`.density`), hydrodynamics in traps
(:mod:`.hydro`) and the confined dipoles (:mod:`.dipoles`)."""
