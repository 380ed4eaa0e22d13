"""Brownian dynamics of active colloids (eq. `mobility-formulation`, ``dR/dt = V``, ``dp/dt = Omega x p``)."""
