"""The ensemble section of a study (``smolu.app.results.run_ensemble``) on the compiled ideal path: its series rows
are the moments of :func:`particles.brownian.estimators.moments` to the bit, and its final state is the bare
kernel's (``make_ideal_integrator``) for the same seed, to the bit, whatever the chunks between samples."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from particles.brownian import estimators
from smolu.app import results as R


def test_series_row_is_the_estimators_bits():
    rng = np.random.default_rng(3)
    pos = rng.normal(size=(64, 3, 3)) * 3.0
    ori = rng.normal(size=(64, 3, 3))
    ori /= np.linalg.norm(ori, axis=-1, keepdims=True)
    centre = [0.25, -0.5, 0.0]
    full = estimators.moments(pos, ori, centres=centre)
    row = R._moment_row(pos, ori, centre)
    assert row["r2"] == [float(full["r2"][0]), float(full["r2"][1])]
    assert row["x4"][0] == float(full["x4"][0][0]) and row["p_z"][0] == float(full["polar"][0][2])
    assert row["r_dot_p"][0] == float(full["r_dot_p"][0])


def test_study_ensemble_ends_in_the_bare_kernels_bits(tmp_path):
    from particles.brownian.integrators import make_ideal_integrator
    from smolu.app.study import ensemble_setup, load_study

    root = Path(__file__).resolve().parents[3]
    study = load_study(root / "examples" / "studies" / "flagship_abp_trap.toml",
                       overrides={"ensemble.realizations": 300, "ensemble.steps": 60, "ensemble.sample_every": 25})
    out = R.run_ensemble(study, R.ResultsFolder(tmp_path / "res", study, fresh=True), quiet=True)
    kw = ensemble_setup(study)
    init, step = make_ideal_integrator(kw["fluid"], kT=kw["kT"], dt=kw["dt"], v0=kw["v0"], omega=kw["omega"],
                                       fields=kw["fields"], plane=kw["plane"])
    st = init(kw["positions"], kw["orientations"], realizations=kw["realizations"], seed=kw["seed"])
    step(st, 60)
    np.testing.assert_array_equal(out["state"].positions, st.positions)
    np.testing.assert_array_equal(out["state"].orientations, st.orientations)
    assert [r["step"] for r in out["series"]] == [0, 25, 50, 60]
    # the last row is the estimators' moments of the final state
    mo = estimators.moments(st.positions, st.orientations, centres=study.adapter.ensemble_centre(study))
    assert out["series"][-1]["r2"] == [float(mo["r2"][0]), float(mo["r2"][1])]
