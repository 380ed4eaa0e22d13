"""Brownian dynamics of active colloids (eq. `mobility-formulation`, ``dR/dt = V``, ``dp/dt = Omega x p``).

* :func:`make_ideal_integrator`: compiled, parallel ensembles without hydrodynamic interactions;
* :func:`make_hydrodynamic_integrator`: full hydrodynamic interactions with Cholesky/Lanczos noise and
  the ``kT div(mu)`` drift;
* :func:`make_integrator` and :data:`KINDS`: every kind (also ``monolayer``, ``fixed_orientation``) with one
  signature, one state (:class:`EnsembleState`) and one error (:class:`SimulationError`), see :mod:`.integrators`;
* :func:`integrate_deterministic`: kT = 0 with an adaptive ODE solver;
* :func:`run_ideal_ensemble`, :func:`run_hydro_ensemble`: runs with samples and checkpoint/resume;
* :mod:`.estimators`: densities on grids with standard errors, moments, MSD, g(r), HDF5;

Body forces and torques are the fields of :mod:`particles.fields`; exact references are in :mod:`particles.exact`.
"""

from . import estimators
from .deterministic import integrate_deterministic
from .ensemble import run_hydro_ensemble, run_ideal_ensemble
from .hydro import make_hydrodynamic_integrator
from .integrators import KINDS, EnsembleState, SimulationError, make_ideal_integrator, make_integrator

__all__ = ["estimators", "make_ideal_integrator", "make_hydrodynamic_integrator", "make_integrator", "KINDS",
           "integrate_deterministic", "run_ideal_ensemble", "run_hydro_ensemble", "EnsembleState", "SimulationError"]
