"""Particle ensembles against the continuum: one-body densities (:mod:`.density`), hydrodynamics in traps
(:mod:`.hydro`), the confined dipoles (:mod:`.dipoles`) and the O(phi) active stress of polar, isotropic and trapped
suspensions (:mod:`.stress`)."""
