"""Brownian dynamics of active colloids (eq. `mobility-formulation`, ``dR/dt = V``, ``dp/dt = Omega x p``).

* :mod:`.forces`: composable body forces and torques (traps and trap lattices, walls, gravity, bottom
  heaviness, constant force/torque, spherical confinement, WCA);
* :func:`make_ideal_integrator`: compiled, parallel ensembles without hydrodynamic interactions;
* :func:`make_hydrodynamic_integrator`: full hydrodynamic interactions with Cholesky/Lanczos noise and
  the ``kT div(mu)`` drift;
* :func:`integrate_deterministic`: kT = 0 with an adaptive ODE solver;
* :func:`run_ideal_ensemble`, :func:`run_hydro_ensemble`: runs with samples and checkpoint/resume;
* :mod:`.estimators`: densities on grids with standard errors, moments, MSD, g(r), HDF5;
* :mod:`.exact`: exact reference results (free and trapped ABPs, sedimentation).
"""

from . import estimators, exact, forces
from .deterministic import integrate_deterministic
from .ensemble import run_hydro_ensemble, run_ideal_ensemble
from .hydro import make_hydrodynamic_integrator
from .integrators import EnsembleState, SimulationError, make_ideal_integrator

__all__ = ["forces", "estimators", "exact", "make_ideal_integrator", "make_hydrodynamic_integrator",
           "integrate_deterministic", "run_ideal_ensemble", "run_hydro_ensemble", "EnsembleState", "SimulationError"]
