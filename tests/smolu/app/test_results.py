"""Results folders: py-pde reads the fields back, attributes carry the study and version, atomic writes,
interrupted runs resume to the same bits, summaries hold the exact references."""

import json
import pathlib
from importlib.metadata import version

import h5py
import numpy as np
import pde
import pytest

import particles
from particles import exact
from particles.brownian import estimators
from particles.brownian.ensemble import run_ideal_ensemble
from smolu.app import results as R
from smolu.app import study as S

STUDIES = pathlib.Path(__file__).parents[3] / "examples" / "studies"
TRAP = """
[study]
model = "abp2d"
name = "trap"
[physics]
kT = 1.0
v0 = 2.0
[physics.trap]
stiffness = 0.75
[numerics]
solver = "euler"
scheme = "upwind"
t_end = 0.3
checkpoint_every = 7
[numerics.grid]
x = [-5.0, 5.0]
y = [-5.0, 5.0]
shape = [12, 12, 8]
[ensemble]
realizations = 3000
steps = 300
dt = 0.002
seed = 9
sample_every = 100
checkpoint_every = 50
[output]
frames = 4
figures = false
"""


def study(text=TRAP, **overrides):
    return S.parse_study(text, overrides=overrides)


def test_atomic_path_keeps_the_old_file_on_failure(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with R.atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("killed")
    assert target.read_text() == "old" and list(tmp_path.iterdir()) == [target]
    with R.atomic_path(target) as tmp:
        tmp.write_text("new")
    assert target.read_text() == "new" and list(tmp_path.iterdir()) == [target]


def test_euler_evolution_equals_py_pde_and_is_stored_for_py_pde(tmp_path):
    """The checkpointed explicit-Euler loop equals ABP2D.evolve (py-pde's own Euler stepper) to round-off;
    fields.h5 is read back by py-pde's FileStorage with the study and version in its info."""
    st = study()
    folder = R.ResultsFolder(tmp_path / "r", st)
    out = R.run_continuum(st, folder, quiet=True)
    eq, grid = S.build_equation(st), S.build_grid(st)
    tg = S.time_grid(st, eq, grid)
    ref = eq.evolve(S.build_initial(st, grid), t_range=0.3, dt=tg["dt"])
    np.testing.assert_allclose(out["field"].data, ref.data, rtol=1e-12, atol=1e-15)
    storage = pde.FileStorage(tmp_path / "r" / "fields.h5", write_mode="readonly")
    np.testing.assert_allclose(storage.times[()], np.arange(5) * 0.3 / 4, rtol=1e-12)
    np.testing.assert_array_equal(storage[-1].data, out["field"].data)
    assert storage[-1].grid == grid
    assert storage.info["smolu_version"] == version("smolu")
    assert S.parse_study(storage.info["study_toml"]).physics_json() == st.physics_json()
    storage.close()
    mass = [f.data.sum() * np.prod(grid.discretization) for f in R.read_fields(tmp_path / "r" / "fields.h5")[1]]
    np.testing.assert_allclose(mass, 1.0, rtol=1e-12)  # the operator is conservative


def _interrupt_after(monkeypatch, module, name, calls):
    """Make ``module.name`` raise KeyboardInterrupt after ``calls`` successful calls."""
    real = getattr(module, name)
    count = {"n": 0}

    def wrapper(*a, **k):
        if count["n"] >= calls:
            raise KeyboardInterrupt
        count["n"] += 1
        return real(*a, **k)

    monkeypatch.setattr(module, name, wrapper)


def test_interrupted_evolution_resumes_to_the_same_bits(tmp_path, monkeypatch):
    st = study()
    full = R.run_continuum(st, R.ResultsFolder(tmp_path / "full", st), quiet=True)["field"].data
    with monkeypatch.context() as m:
        _interrupt_after(m, R, "_write_continuum_checkpoint", 2)
        with pytest.raises(KeyboardInterrupt):
            R.run_continuum(st, R.ResultsFolder(tmp_path / "cut", st), quiet=True)
    with h5py.File(tmp_path / "cut" / "continuum.ckpt.h5") as f:
        assert 0 < f.attrs["step"] < S.time_grid(st, S.build_equation(st), S.build_grid(st))["total"]
    resumed = R.run_continuum(st, R.ResultsFolder(tmp_path / "cut", st), quiet=True)["field"].data
    np.testing.assert_array_equal(resumed, full)
    a, b = (R.read_fields(tmp_path / d / "fields.h5") for d in ("full", "cut"))
    np.testing.assert_array_equal(a[0], b[0])
    for fa, fb in zip(a[1], b[1]):
        np.testing.assert_array_equal(fa.data, fb.data)


def test_imex_evolution_resumes_to_the_same_bits(tmp_path, monkeypatch):
    st = study(**{"numerics.solver": "imex", "numerics.checkpoint_every": 3})
    full = R.run_continuum(st, R.ResultsFolder(tmp_path / "full", st), quiet=True)["field"].data
    with monkeypatch.context() as m:
        _interrupt_after(m, R, "_write_continuum_checkpoint", 1)
        with pytest.raises(KeyboardInterrupt):
            R.run_continuum(st, R.ResultsFolder(tmp_path / "cut", st), quiet=True)
    resumed = R.run_continuum(st, R.ResultsFolder(tmp_path / "cut", st), quiet=True)["field"].data
    np.testing.assert_array_equal(resumed, full)


def _dragged(shape, scheme):
    """The TRAP study with its trap dragged at u = 0.8 along x from a gaussian at the origin, to t = 2."""
    text = (TRAP.replace("stiffness = 0.75", "stiffness = 0.75\ncentre = [0.0, 0.0]\nvelocity = [0.8, 0.0]")
            .replace("t_end = 0.3", "t_end = 2.0").replace("x = [-5.0, 5.0]", "x = [-5.0, 7.0]")
            .replace("shape = [12, 12, 8]", f"shape = {shape}").replace('scheme = "upwind"', f'scheme = "{scheme}"')
            + '[numerics.initial]\nkind = "gaussian"\nwidth = 1.0\n')
    return study(text)


@pytest.mark.slow
def test_dragged_trap_continuum_follows_the_exact_mean(tmp_path):
    """A trap dragged at u: the trap force is linear and exerts no torque, so for any v0 the mean obeys
    d<x>/dt = -kappa (<x> - u t) (kappa = mu_T k) and <x>(t) = u t - (u/kappa)(1 - exp(-kappa t)) from <x>(0) = 0.
    The app's evolution evaluates the trap at each step's time: upwind converges to it at first order (errors
    -6.7 %, -3.4 % measured), central at second order in h (-1.1e-3 at h = 0.5)."""
    errors = {}
    for shape, scheme in (("[24, 20, 8]", "upwind"), ("[48, 40, 8]", "upwind"), ("[24, 20, 8]", "central")):
        st = _dragged(shape, scheme)
        f = R.run_continuum(st, R.ResultsFolder(tmp_path / f"{scheme}{shape[1:3]}", st), quiet=True)["field"]
        x = f.grid.axes_coords[0]
        mean_x = float((f.data.sum(axis=(1, 2)) * x).sum() / f.data.sum())
        kappa = 0.75 * st.geometry.mu_t
        exact_x = 0.8 * 2.0 - 0.8 / kappa * (1 - np.exp(-kappa * 2.0))
        errors[shape, scheme] = mean_x / exact_x - 1
    coarse, fine = errors["[24, 20, 8]", "upwind"], errors["[48, 40, 8]", "upwind"]
    assert 1.8 < coarse / fine < 2.2 and abs(fine) < 0.04  # first order towards the exact mean
    assert abs(errors["[24, 20, 8]", "central"]) < 2e-3  # a static trap at the origin would give 0 (error -100 %)


def test_switched_trap_evolution_resumes_to_the_same_bits(tmp_path, monkeypatch):
    """The on/off trap (time-dependent rate) through checkpoints: a cut run resumed from its checkpoint
    ends in the bits of an uninterrupted one (the time of each step comes from the step count)."""
    st = study(TRAP.replace("stiffness = 0.75", "stiffness = 0.75\nswitch_period = 0.1\non_fraction = 0.5"))
    assert S.build_equation(st).time_dependent
    full = R.run_continuum(st, R.ResultsFolder(tmp_path / "full", st), quiet=True)["field"].data
    static = R.run_continuum(study(), R.ResultsFolder(tmp_path / "static", study()), quiet=True)["field"].data
    assert np.abs(full - static).max() > 1e-3 * static.max()  # the switching changes the density
    with monkeypatch.context() as m:
        _interrupt_after(m, R, "_write_continuum_checkpoint", 2)
        with pytest.raises(KeyboardInterrupt):
            R.run_continuum(st, R.ResultsFolder(tmp_path / "cut", st), quiet=True)
    resumed = R.run_continuum(st, R.ResultsFolder(tmp_path / "cut", st), quiet=True)["field"].data
    np.testing.assert_array_equal(resumed, full)


@pytest.mark.slow  # (moved to the slow checks to keep the default run under 15 min)
def test_switched_trap_study_particles_agree_with_the_continuum(tmp_path):
    """The shipped on/off-trap study (Rex-Loewen protocol): the continuum, stepped with the trap of each step's time,
    against 2e4 particles through the same time-dependent field, cell by cell at t_end (about 25 s; measured with
    the particles drawn from the continuum's initial gaussian: chi2/dof 1.26 over 361 (x, y) terms and 1.08 over 457
    (x, theta) terms, every trust check passes; a static trap gives <r^2> = 4.6)."""
    import json

    from smolu.app.cli import main

    assert main(["compare", str(STUDIES / "abp2d_switched_trap.toml"), "--out", str(tmp_path), "-q"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    for cmp in summary["compare"]["values"].values():
        assert cmp["chi2_per_dof"] < 1 + 5 * (2 / cmp["cells"]) ** 0.5
    ens, cont = summary["ensemble"]["values"], summary["continuum"]["values"]
    r2, se = ens["r2"]
    assert abs(cont["r2"] - r2) < 5 * se and cont["r2"] > 3 * 4.6667  # the off phases spread the cloud


def test_ensemble_in_chunks_equals_one_run_and_resumes_to_the_same_bits(tmp_path, monkeypatch):
    """The CLI runs the ensemble in checkpointed chunks (for progress and resume); the final state equals a
    single run_ideal_ensemble call, and an interrupted run resumed from its checkpoint equals both."""
    st = study()
    kw = S.ensemble_setup(st)
    one = run_ideal_ensemble(**kw, n_steps=300).state
    got = R.run_ensemble(st, R.ResultsFolder(tmp_path / "full", st), quiet=True)["state"]
    np.testing.assert_array_equal(got.positions, one.positions)
    np.testing.assert_array_equal(got.orientations, one.orientations)
    with monkeypatch.context() as m:
        import particles.brownian.ensemble as E

        _interrupt_after(m, E, "run_ideal_ensemble", 3)  # three chunks of 50 steps, then killed
        with pytest.raises(KeyboardInterrupt):
            R.run_ensemble(st, R.ResultsFolder(tmp_path / "cut", st), quiet=True)
    res = R.run_ensemble(st, R.ResultsFolder(tmp_path / "cut", st), quiet=True)
    np.testing.assert_array_equal(res["state"].positions, one.positions)
    full_series = json.loads((tmp_path / "full" / "ensemble.series.json").read_text())
    assert res["series"] == full_series and [r["step"] for r in full_series] == [0, 100, 200, 300]
    arrays, params = estimators.load(tmp_path / "cut" / "ensemble.h5", "final")
    np.testing.assert_array_equal(arrays["positions"], one.positions)
    assert params["step"] == 300
    with h5py.File(tmp_path / "cut" / "ensemble.h5") as f:
        assert f.attrs["smolu_version"] == version("smolu") and "[ensemble]" in f.attrs["study_toml"]


def test_a_folder_of_another_study_is_refused_and_fresh_replaces_it(tmp_path):
    st = study()
    R.ResultsFolder(tmp_path, st)
    (tmp_path / "fields.h5").write_text("x")
    with pytest.raises(S.StudyError, match=r"holds a different study \(differs in physics.kT\)"):
        R.ResultsFolder(tmp_path, study(**{"physics.kT": 2.0}))
    R.ResultsFolder(tmp_path, study(**{"physics.kT": 2.0}), fresh=True)
    assert not (tmp_path / "fields.h5").exists()
    assert json.loads((tmp_path / "study.json").read_text())["study"]["physics"]["kT"] == 2.0


def test_trap3d_summary_against_the_exact_moments(tmp_path):
    text = ("[study]\nmodel = \"trap3d\"\n[physics]\nkT = 1.0\nv0 = 2.0\n[physics.trap]\nstiffness = 0.75\n"
            "[numerics.grid]\nr_max = 14.0\nshape = [60, 16]\n[output]\nfigures = false\n")
    st = S.parse_study(text)
    folder = R.ResultsFolder(tmp_path, st)
    vals = R.run_continuum(st, folder, quiet=True)
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    want = exact.trap_moments(3, fluid.mu_t, fluid.mu_r, 2.0, 0.75 * fluid.mu_t)
    assert vals["exact_r2"] == pytest.approx(want["r2"], rel=1e-14)
    # second-order grid: 60 x 16 cells give <r^2> to 0.5 % (tests/smolu/test_trap3d.py: Richardson to 2e-4)
    assert vals["r2"] == pytest.approx(want["r2"], rel=5e-3)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["continuum"]["values"]["r2"] == vals["r2"]
    assert "vs exact 5.3333" in (tmp_path / "summary.txt").read_text()


def test_sedimentation_and_pressure_summaries_against_exact(tmp_path):
    """2D sedimentation tail vs the exact Mathieu condition (1 % on 120 x 32 cells, second order) and the
    soft-wall pressure vs the ideal-ABP sum rule rho_b (D_T + v0^2/(2 D_R))/mu_T (0.3 % on 300 x 32)."""
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    st = S.parse_study("[study]\nmodel = \"abp2d\"\n[physics]\nkT = 1.0\nv0 = 2.0\n[physics.gravity]\nweight = 0.75\n"
                       "[numerics.grid]\nx = [0.0, 1.0]\ny = [0.0, 36.0]\nshape = [3, 120, 32]\n"
                       "periodic = [true, false]\n[output]\nfigures = false\n")
    vals = R.run_continuum(st, R.ResultsFolder(tmp_path / "s", st), quiet=True)
    tail = exact.sedimentation_decay(2, fluid.mu_t, fluid.mu_r, 2.0, 0.75 * fluid.mu_t)
    assert vals["exact_decay_length"] == pytest.approx(tail.decay_length, rel=1e-14)
    assert vals["decay_length"] == pytest.approx(tail.decay_length, rel=1e-2)
    assert vals["polar_order"] == pytest.approx(tail.polar_order, rel=2e-2)
    st = S.load_study(STUDIES / "abp2d_soft_wall_pressure.toml", overrides={"output.figures": False})
    vals = R.run_continuum(st, R.ResultsFolder(tmp_path / "p", st), quiet=True)
    rho_b = vals["bulk_density"]
    assert vals["pressure_y_low"] == pytest.approx(rho_b * (fluid.mu_t + 2.0**2 / 2) / fluid.mu_t, rel=3e-3)
