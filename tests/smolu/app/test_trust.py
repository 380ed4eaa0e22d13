"""Trust checks of studies (smolu.app.trust through the CLI): each silent failure a new user met now exits 3 with
advice naming what to change, the fixed study exits 0, and the estimates behind the checks are right."""

import json

import numpy as np
import pytest

from smolu.app import results as R
from smolu.app.cli import main
from smolu.app.study import parse_study

TRAP = """
[study]
model = "abp2d"
[physics]
kT = 1.0
v0 = {v0}
[physics.trap]
stiffness = 1.0
[numerics]
scheme = "{scheme}"
[numerics.grid]
x = [{lo}, {hi}]
y = [{lo}, {hi}]
shape = {shape}
[output]
figures = false
"""


def _run(tmp_path, text, *extra, cmd="run"):
    path = tmp_path / "study.toml"
    path.write_text(text)
    out = tmp_path / "out"
    code = main([cmd, str(path), "--out", str(out), "-q", "--fresh", *extra])
    return code, out, json.loads((out / "summary.json").read_text())


def _failed(summary):
    return {c["name"]: c for c in summary["trust"]["checks"] if not c["ok"]}


def test_a_box_that_clips_the_density_exits_3_and_names_the_key(tmp_path, capsys):
    """<r^2> = 2 kT/k = 2 in a box [-1.5, 1.5]^2: exit 3, the edge checks fail naming numerics.grid.x and .y, the
    results are written; the box [-5, 5] with h = 0.1 passes every check (the central scheme's error of <r^2> is
    -h^2/4 here: -1.6 % at h = 0.25 would fail the default accuracy of 1 %)."""
    code, out, s = _run(tmp_path, TRAP.format(v0=0.0, scheme="central", lo=-1.5, hi=1.5, shape=[24, 24, 8]))
    err = capsys.readouterr().err
    failed = _failed(s)
    assert code == 3 and not s["trust"]["ok"]
    assert {"edge_mass_x_low", "edge_mass_x_high", "edge_mass_y_low", "edge_mass_y_high"} <= set(failed)
    assert failed["edge_mass_x_low"]["value"] > 0.01 and "widen numerics.grid.x" in err
    assert failed["exact_r2"]["value"] > 0.3  # 41 % low, as the user found
    assert (out / "fields.h5").exists() and "[trust]" in (out / "summary.txt").read_text()
    code, out, s = _run(tmp_path, TRAP.format(v0=0.0, scheme="central", lo=-5.0, hi=5.0, shape=[100, 100, 4]))
    assert code == 0 and s["trust"]["ok"], _failed(s)
    assert s["continuum"]["values"]["rel_error_r2"] == pytest.approx(-0.1**2 / 4, rel=0.01)


def test_accept_untrusted_exits_0_and_keeps_the_flag(tmp_path, capsys):
    code, out, s = _run(tmp_path, TRAP.format(v0=0.0, scheme="central", lo=-1.5, hi=1.5, shape=[24, 24, 8]),
                        "--accept-untrusted")
    assert code == 0 and not s["trust"]["ok"] and s["trust"]["accepted"] == "--accept-untrusted"
    assert "FAILED (accepted: --accept-untrusted)" in (out / "summary.txt").read_text()


def test_an_8_cell_grid_with_the_central_scheme(tmp_path, capsys):
    """The active trap on 8 x 8 x 8 cells of h = 2: the trap width and persistence length are not resolved and the
    moments are far off; exit 3."""
    code, out, s = _run(tmp_path, TRAP.format(v0=2.0, scheme="central", lo=-8.0, hi=8.0, shape=[8, 8, 8]))
    failed = _failed(s)
    assert code == 3
    assert {"resolution_trap_width", "resolution_persistence_length", "exact_r2"} <= set(failed)
    assert failed["resolution_trap_width"]["value"] == pytest.approx(2.0 / 1.0)


def test_the_upwind_scheme_error_is_estimated_and_named(tmp_path, capsys):
    """Upwind at 24 x 24 x 12 (h = 2/3): <r^2> far above the exact value; the Richardson estimate (order 1) says so
    and names the central scheme."""
    code, out, s = _run(tmp_path, TRAP.format(v0=2.0, scheme="upwind", lo=-8.0, hi=8.0, shape=[24, 24, 12]))
    failed = _failed(s)
    assert code == 3 and failed["exact_r2"]["value"] > 0.1
    assert failed["discretisation_r2"]["value"] > 0.1 and "central" in failed["discretisation_r2"]["advice"]


def test_the_richardson_estimate_is_the_true_error_of_the_central_scheme(tmp_path):
    """Central scheme, second order: the estimate from 32 x 32 x 16 and 16 x 16 x 8 equals the error against the
    exact <r^2> of the closed moment hierarchy to 10 % of itself (measured: 24/48 cells give 1.08 % vs 1.07 %)."""
    st = parse_study(TRAP.format(v0=2.0, scheme="central", lo=-8.0, hi=8.0, shape=[32, 32, 16]))
    v = R.run_continuum(st, R.ResultsFolder(tmp_path, st), quiet=True)
    est = v["discretisation_error"]["r2"] / v["r2"]
    assert est == pytest.approx(abs(v["rel_error_r2"]), rel=0.1)
    assert abs(v["rel_error_r2"]) > 0.01  # a real error to estimate


WALLS = """
[study]
model = "abp2d"
[physics]
kT = 1.0
v0 = 2.0
[numerics]
scheme = "central"
[numerics.grid]
x = [0.0, 1.0]
y = [0.0, {ly}]
shape = [3, {ny}, 16]
periodic = [true, false]
[output]
figures = false
"""


def test_a_coarse_hard_wall_pressure_fails_the_sum_rule(tmp_path, capsys):
    """Hard walls at h = 1.16 (cell Peclet number v0 h/(2 D_T) = 0.87): the pressure misses the ideal-gas sum rule
    by several per cent and the check says so; h = 0.0773 meets it."""
    code, out, s = _run(tmp_path, WALLS.format(ly=23.2, ny=20))
    failed = _failed(s)
    assert code == 3 and failed["exact_pressure_sum_rule"]["value"] > 0.02
    code, out, s = _run(tmp_path, WALLS.format(ly=23.2, ny=300))
    assert code == 0, _failed(s)
    assert s["continuum"]["values"]["pressure_ratio"] == pytest.approx(1.0, abs=0.01)


ENSEMBLE = """
[ensemble]
realizations = {m}
steps = {steps}
dt = 2e-3
seed = 3
sample_every = {every}
[compare]
min_counts = {min_counts}
"""


def test_a_comparison_over_no_cells_exits_3(tmp_path, capsys):
    text = TRAP.format(v0=2.0, scheme="central", lo=-8.0, hi=8.0, shape=[32, 32, 16]) + ENSEMBLE.format(
        m=400, steps=200, every=20, min_counts=1e9)
    code, out, s = _run(tmp_path, text, cmd="compare")
    failed = _failed(s)
    assert code == 3 and {"cells_xy", "cells_xtheta"} <= set(failed)
    assert "compare.min_counts" in failed["cells_xy"]["advice"]


def test_an_unrelaxed_ensemble_is_flagged_and_analysis_keys_do_not_rerun_it(tmp_path, capsys):
    """Particles started at the trap centre and stopped at t = 0.4 (the trap relaxes over 1/(mu_T k) = 1): their
    <r^2> still rises, so relaxed_r2 fails. Changing only compare.min_counts re-analyses the stored ensemble (the
    same final positions, no rerun) and the checkpoints are gone after the successful command."""
    text = TRAP.format(v0=2.0, scheme="central", lo=-8.0, hi=8.0, shape=[32, 32, 16]) + ENSEMBLE.format(
        m=4000, steps=200, every=20, min_counts=25.0)
    code, out, s = _run(tmp_path, text, "--accept-untrusted", cmd="compare")
    assert code == 0 and "relaxed_r2" in _failed(s)
    assert _failed(s)["relaxed_r2"]["value"] > 10
    assert not (out / "ensemble.ckpt.h5").exists() and not (out / "ensemble.series.json").exists()
    from particles.brownian import estimators

    pos0 = estimators.load(out / "ensemble.h5", "final")[0]["positions"]
    path = tmp_path / "study.toml"
    path.write_text(text.replace("min_counts = 25.0", "min_counts = 50.0"))
    assert main(["compare", str(path), "--out", str(out), "-q", "--accept-untrusted"]) == 0
    assert "read back from ensemble.h5" in (out / "summary.txt").read_text()
    np.testing.assert_array_equal(estimators.load(out / "ensemble.h5", "final")[0]["positions"], pos0)
    s2 = json.loads((out / "summary.json").read_text())
    assert s2["compare"]["values"]["xy"]["cells"] < s["compare"]["values"]["xy"]["cells"]


EVOLVE = """
[study]
model = "abp2d"
[physics]
kT = 1.0
v0 = 2.0
[physics.trap]
stiffness = 1.0
[numerics]
solver = "euler"
t_end = 0.05
[numerics.grid]
x = [-4.0, 4.0]
y = [-4.0, 4.0]
shape = [32, 32, 8]
[numerics.initial]
kind = "gaussian"
width = 0.6
[ensemble]
realizations = 4000
steps = 25
dt = 2e-3
{start}
[output]
frames = 1
figures = false
"""


def test_both_sides_of_a_time_evolution_start_from_the_same_density(tmp_path, capsys):
    """A point start against a gaussian of width 0.6 fails initial_r2; without ensemble.start the particles are drawn
    from the continuum's initial gaussian and the initial <r^2> agree within the standard error."""
    code, out, s = _run(tmp_path, EVOLVE.format(start="start = [0.0, 0.0, 0.0]"), "--accept-untrusted", cmd="compare")
    assert "initial_r2" in _failed(s)
    code, out, s = _run(tmp_path, EVOLVE.format(start=""), "--accept-untrusted", cmd="compare")
    checks = {c["name"]: c for c in s["trust"]["checks"]}
    assert checks["initial_r2"]["ok"] and checks["initial_r2"]["value"] < 3
    assert checks["final_time"]["ok"] and checks["moment_series_r2"]["ok"]
    series = s["continuum"]["values"]["series"]
    assert series["time"] == pytest.approx([0.0, 0.05]) and len(series["r2"]) == 2
    # particles that stop at half the continuum's t_end are flagged
    code, out, s = _run(tmp_path, EVOLVE.format(start="").replace("steps = 25", "steps = 12"), "--accept-untrusted",
                        cmd="compare")
    assert _failed(s)["final_time"]["value"] == pytest.approx(13.0)


def test_the_error_field_is_the_error_against_the_exact_point_values():
    """Passive trap, c ~ exp(-r^2/2): the per-cell Richardson estimate from 40 and 20 cells per axis equals the
    error of the 40-cell solution against the exact density at the cell centres to 10 % in norm (measured 4 %); the
    finite-volume values are point values (against the exact cell averages the estimate is off by a third)."""
    from smolu.app import trust as TR
    from smolu.app.study import build_equation, build_grid

    st = parse_study(TRAP.format(v0=0.0, scheme="central", lo=-5.0, hi=5.0, shape=[40, 40, 4]))
    grid = build_grid(st)
    fine = build_equation(st).steady_state(grid)
    cs = TR.coarse_study(st)
    coarse = build_equation(cs).steady_state(build_grid(cs))
    est = TR.error_field(fine, coarse, 2)
    x, y = grid.axes_coords[:2]
    exact = np.exp(-(x[:, None] ** 2 + y[None, :] ** 2) / 2)[..., None] * np.ones((1, 1, 4))
    exact /= exact.sum() * np.prod(grid.discretization)
    true = fine.data - exact
    assert np.abs(true).max() / exact.max() > 5e-3  # an error worth estimating
    assert np.linalg.norm(est - true) / np.linalg.norm(true) < 0.1


def test_an_evolution_is_checked_against_the_exact_moments_at_every_frame(tmp_path, capsys):
    """The trap's <r^2>(t), <r.p>(t) of the closed hierarchy (particles.exact.trap_moments_time, from the continuum's
    own initial moments) at every saved frame: upwind on 16 x 16 x 8 misses them by more than 10 %; central on
    48 x 48 x 16 meets them to 1 %."""
    evolve = EVOLVE.split("[ensemble]")[0] + "[output]\nframes = 4\nfigures = false\n"
    evolve = evolve.replace("t_end = 0.05", "t_end = 1.0").replace('solver = "euler"', 'solver = "euler"\nscheme = "{s}"')
    code, out, s = _run(tmp_path, evolve.format(s="upwind").replace("[32, 32, 8]", "[16, 16, 8]"))
    failed = _failed(s)
    assert code == 3 and failed["exact_series_r2"]["value"] > 0.1
    assert len(s["continuum"]["values"]["series"]["r2"]) == 5
    code, out, s = _run(tmp_path, evolve.format(s="central").replace("[32, 32, 8]", "[48, 48, 16]"))
    checks = {c["name"]: c for c in s["trust"]["checks"]}
    assert checks["exact_series_r2"]["ok"] and checks["exact_series_r_dot_p"]["ok"]


def test_the_moment_model_is_compared_cell_by_cell(tmp_path, capsys):
    """polar2d has no orientation cells, but its density rho(x, y) and the marginals are compared with the particles
    (the abp2d ensemble), with the continuum's Richardson error of rho."""
    from pathlib import Path

    text = (Path(__file__).parents[3] / "examples" / "studies" / "polar2d_trap.toml").read_text().split("[quick]")[0]
    text = text.replace("shape = [64, 64]", "shape = [32, 32]") + ENSEMBLE.format(m=10000, steps=1500, every=300,
                                                                                   min_counts=25.0)
    code, out, s = _run(tmp_path, text, "--accept-untrusted", cmd="compare")
    cmp = s["compare"]["values"]
    assert {"xy", "x", "y"} <= set(cmp) and cmp["xy"]["cells"] > 50
    assert cmp["xy"]["chi2_per_dof"] < 1 + 5 * (2 / cmp["xy"]["dof"]) ** 0.5


def test_free_abps_spread_by_the_exact_mean_square_displacement(tmp_path, capsys):
    """No trap: <r^2>(t) = <r^2>(0) + MSD_free(t) (particles.exact.msd_free) at every frame; on cells
    of a box that the cloud does not reach by t = 1 (h = 0.25, 64 x 64 x 16) the continuum meets it to 1 %; with h =
    1.33 (12 x 12 x 8) it does not."""
    text = EVOLVE.split("[ensemble]")[0].replace("[physics.trap]\nstiffness = 1.0\n", "")
    text = text.replace("t_end = 0.05", "t_end = 1.0").replace("[-4.0, 4.0]", "[-8.0, 8.0]")
    text += "[output]\nframes = 4\nfigures = false\n"
    code, out, s = _run(tmp_path, text.replace("[32, 32, 8]", "[64, 64, 16]"))
    checks = {c["name"]: c for c in s["trust"]["checks"]}
    assert checks["exact_series_r2"]["ok"] and checks["exact_series_r_dot_p"]["ok"], _failed(s)
    code, out, s = _run(tmp_path, text.replace("[32, 32, 8]", "[12, 12, 8]"))
    assert "exact_series_r2" in _failed(s)


def test_an_unrelaxed_sedimentation_ensemble_exits_3(tmp_path, capsys):
    """The new user's 3D sedimentation: particles started at z = 1 and stopped at t = 0.3, long before the tail
    fills (D_eff/v_s^2 = 2): <z> = 0.87 against the continuum's 1.72 (about 50 standard errors), and rho(z) per
    cell far off, so compare exits 3 naming the relaxation. (Their <z> series has reached a plateau by then: the
    drift check over the second half alone, 1.6 standard errors, would not see it.)"""
    from pathlib import Path

    path = Path(__file__).parents[3] / "examples" / "studies" / "height3d_sedimentation.toml"
    out = tmp_path / "out"
    code = main(["compare", str(path), "--out", str(out), "-q", "--set", "ensemble.start=[0.0, 0.0, 1.0]",
                 "--set", "ensemble.steps=300", "--set", "ensemble.sample_every=30", "--set",
                 "ensemble.realizations=5000", "--set", "numerics.grid.shape=[96, 12]", "--no-figures"])
    s = json.loads((out / "summary.json").read_text())
    failed = _failed(s)
    assert code == 3 and "moment_mean_height" in capsys.readouterr().err
    assert failed["moment_mean_height"]["value"] > 20 and "relaxation" in failed["moment_mean_height"]["advice"]
    assert failed["chi2_rho_z"]["value"] > 5
