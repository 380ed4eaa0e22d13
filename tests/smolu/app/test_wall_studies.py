"""Issue 12, comparisons (b) and (c): particles (ideal kind on particles.Wall: one-body mu(z), the Ito drift,
the lone swimmer's image-induced motion) against ABPHeight3D on the same Wall, through the study layer and
``smolu compare``, at small sizes with stated statistical tolerances.

Tolerances: a chi2/dof over C cells of independent z-scores has a standard deviation sqrt(2/C); we accept
``chi2/dof < 1 + 5 sqrt(2/C)`` (plus 0.25 for the O(dt) Euler-Maruyama bias and the continuum's discretisation,
both below 1 % here), and every moment within 4 standard errors. Checked on 3 other seeds (passive, active) and
2 (pushers, pullers) besides the fixed ones: the largest rho(z) chi2/dof was 1.79 over 30 cells (limit 2.54),
the largest moment |z| 2.6. The controls (Ito drift dropped in the particles,
mu(z) dropped in the continuum, the stresslet dropped in one side) must fail the same criteria by far.
"""

import json
import math
import pathlib

import numpy as np
import pytest

from smolu.app import results as R
from smolu.app import study as S
from smolu.app.cli import main

STUDIES = pathlib.Path(__file__).parents[3] / "examples" / "studies"


def chi2_ok(chi2, cells, slack=0.25):
    return cells > 0 and chi2 < 1 + 5 * math.sqrt(2 / cells) + slack


def run(tmp_path, name, overrides=None, monkeypatch=None):
    """``smolu compare`` of an example study with overrides: (summary values, the <z> series)."""
    st = S.load_study(STUDIES / name, overrides={"output.figures": False, **(overrides or {})})
    folder = R.ResultsFolder(tmp_path / st.name, st)
    vals = R.run_compare(st, folder, quiet=True)
    summary = json.loads((folder.path / "summary.json").read_text())
    series = json.loads((folder.path / "ensemble.series.json").read_text())
    return st, vals, summary, series


def moment_z(summary, key):
    """(particles - continuum) / SE of the moment ``key`` (mean_height, mean_polar)."""
    p, se = summary["ensemble"]["values"][key]
    return (p - summary["continuum"]["values"][key]) / se


def assert_relaxed(series):
    """The <z> series has relaxed: its last three samples agree with each other within 4 SE (no drift left)."""
    tail = series[-3:]
    zs = [r["z"][0] for r in tail]
    se = max(r["z"][1] for r in tail)
    assert max(zs) - min(zs) < 4 * math.sqrt(2) * se, [r["z"] for r in series]


def assert_agree(summary):
    c = summary["compare"]["values"]
    # the (z, u) cells hold 10-60 particles: their chi2 with the ensemble's own (observed-count) errors magnifies
    # a deficit in one cell, so those cells are judged by Pearson's chi2 (expected-count errors); the rho(z)
    # marginal by both
    if c["zu"]["cells"]:
        assert chi2_ok(c["zu"]["pearson_chi2_per_dof"], c["zu"]["cells"]), c["zu"]
    assert chi2_ok(c["rho_z"]["chi2_per_dof"], c["rho_z"]["cells"]), c["rho_z"]
    assert chi2_ok(c["rho_z"]["pearson_chi2_per_dof"], c["rho_z"]["cells"]), c["rho_z"]
    for k in ("fraction", "u", "u2"):
        assert abs(c["near_wall"][f"{k}_z"]) < 4, (k, c["near_wall"])
    assert abs(moment_z(summary, "mean_height")) < 4
    assert abs(moment_z(summary, "mean_polar")) < 4


# ---------------------------------------------------------------------------------------------- (b) passive, active
PASSIVE_SMALL = {"ensemble.realizations": 4000, "ensemble.steps": 1000, "ensemble.dt": 5e-3,
                 "ensemble.sample_every": 100, "numerics.grid.shape": [90, 4]}


def test_passive_spheres_on_the_wall_agree_and_the_ito_drift_matters(tmp_path, monkeypatch):
    """Passive: particles against the continuum (= the Boltzmann law, checked in the summary to 2 %); the same
    ensemble without the Ito drift kT d mu_perp/dz piles up at the wall (density ~ exp(-U/kT)/mu_perp(z)) and
    fails the rho(z) marginal by far."""
    st, vals, summary, series = run(tmp_path, "height3d_wall_passive.toml", PASSIVE_SMALL)
    assert summary["continuum"]["values"]["passive_boltzmann_error"] < 0.05
    assert_relaxed(series)
    assert_agree(summary)

    import particles

    monkeypatch.setattr(particles.Wall, "self_mobility_divergence",
                        lambda self, positions: np.zeros((np.asarray(positions).reshape(-1, 3).shape[0], 6)))
    _, _, bad, _ = run(tmp_path / "no_ito", "height3d_wall_passive.toml", PASSIVE_SMALL)
    c = bad["compare"]["values"]
    assert not chi2_ok(c["rho_z"]["chi2_per_dof"], c["rho_z"]["cells"], slack=2.0), c["rho_z"]
    assert c["near_wall"]["fraction_z"] > 6 and moment_z(bad, "mean_height") < -6


@pytest.mark.slow  # (moved to the slow checks to keep the default run under 15 min)
def test_active_spheres_on_the_wall_agree_and_mu_of_z_matters(tmp_path):
    """Active neutral swimmers (v0 = 3): particles against the continuum on the Wall; the continuum with bulk
    mobilities (physics.geometry = unbounded: no mu(z), no image propulsion; the same fields) misses the
    particles' <z> and near-wall fraction by many standard errors."""
    small = {**PASSIVE_SMALL, "ensemble.realizations": 4000, "ensemble.steps": 1600, "ensemble.dt": 2.5e-3,
             "ensemble.sample_every": 200}
    st, vals, summary, series = run(tmp_path, "height3d_wall_active.toml", small)
    assert_relaxed(series)
    assert_agree(summary)
    bulk = S.load_study(STUDIES / "height3d_wall_active.toml", overrides={**small, "physics.geometry": "unbounded"})
    eq = S.build_equation(bulk)
    field = eq.steady_state(S.build_grid(bulk))
    from smolu.app import adapters

    nw = summary["compare"]["values"]["near_wall"]
    layer = adapters.get("height3d").layer(field, nw["height"])
    p, se = summary["ensemble"]["values"]["mean_height"]
    assert (p - eq.moments(field)["z"]) / se > 5
    assert (nw["fraction_particles"][0] - layer["fraction"]) / nw["fraction_particles"][1] < -5


# ---------------------------------------------------------------------------------------------- (c) pushers, pullers
SWIMMERS_SMALL = {"ensemble.realizations": 1300, "ensemble.steps": 600, "ensemble.dt": 3.5e-3,
                  "ensemble.sample_every": 100, "numerics.grid.shape": [140, 6]}


@pytest.mark.slow
def test_pushers_lie_flatter_and_accumulate_more_than_pullers(tmp_path, monkeypatch):
    """Pushers (V2s = +5) and pullers (V2s = -5) on the wall, particles against the continuum (each within the
    error budget); near the wall the pushers lie flatter (<u^2> smaller) in both, significantly in the particles
    (> 3 SE), and the continuum has them accumulate more (a 1 % effect: the particles' difference agrees with it
    within 3 SE but does not resolve it at this size). Control: the pushers' particles against the continuum of
    pullers (the sign of V2s flipped on one side) fail the near-wall <u^2> by > 3 SE."""
    out = {}
    for name in ("pushers", "pullers"):
        st, vals, summary, series = run(tmp_path, f"height3d_wall_{name}.toml", SWIMMERS_SMALL)
        assert_relaxed(series)
        assert_agree(summary)
        out[name] = summary["compare"]["values"]["near_wall"]
    push, pull = out["pushers"], out["pullers"]
    assert push["u2_continuum"] < pull["u2_continuum"] - 0.05
    d, se = pull["u2_particles"][0] - push["u2_particles"][0], math.hypot(pull["u2_particles"][1],
                                                                            push["u2_particles"][1])
    assert d > 3 * se, (d, se)  # 4.4 SE expected at this size (3.7 and 3.8 at 1000 realizations, seeds 201, 202)
    assert push["fraction_continuum"] > pull["fraction_continuum"]
    d_c = push["fraction_continuum"] - pull["fraction_continuum"]
    d_p = push["fraction_particles"][0] - pull["fraction_particles"][0]
    assert abs(d_p - d_c) < 3 * math.hypot(push["fraction_particles"][1], pull["fraction_particles"][1])
    # control: the stresslet's sign flipped on one side: the pushers' particles against the pullers' continuum
    assert (push["u2_particles"][0] - pull["u2_continuum"]) / push["u2_particles"][1] < -3


def test_plane_ensembles_need_a_steric_wall_with_a_margin():
    """A plane study with [ensemble] needs [physics.walls] 20 kT above the grid start (and, without gravity, below
    its top); its ensemble starts far from the boundary; the bulk fluid keeps its ensembles."""
    text = (STUDIES / "height3d_wall_passive.toml").read_text()
    with pytest.raises(S.StudyError, match=r"physics.walls.low = 1.2 must lie above numerics.grid.z\[0\] = 1 with "
                                           r"k \(low - z0\)\^2 / 2 >= 20 kT"):
        S.parse_study(text, overrides={"physics.walls.low": 1.2})
    start = text.index("[physics.walls]")
    no_walls = text[:start] + text[text.index("[numerics.grid]"):]
    with pytest.raises(S.StudyError, match=r"need a steric \[physics.walls\]"):
        S.parse_study(no_walls)
    no_gravity = text[:text.index("[physics.gravity]")] + text[start:]
    with pytest.raises(S.StudyError, match=r"without \[physics.gravity\] physics.walls.high = 9.8 must confine"):
        S.parse_study(no_gravity, overrides={"physics.walls.high": 9.8})
    kw = S.ensemble_setup(S.parse_study(text))
    assert not kw["fluid"].uniform and "slip" not in kw
    assert kw["positions"][..., 2].min() > 1.2  # drawn from the Boltzmann law: far from the boundary
    assert S.ensemble_setup(S.parse_study(text, overrides={"physics.geometry": "unbounded"}))["fluid"].uniform


def test_the_cli_compares_a_wall_study(tmp_path):
    assert main(["compare", str(STUDIES / "height3d_wall_passive.toml"), "--quick", "--out", str(tmp_path), "-q"]) == 0
    txt = (tmp_path / "summary.txt").read_text()
    assert "rho(z) marginal: chi2/dof" in txt and "near the wall (z < 3" in txt


# ---------------------------------------------------------------------------------------------- (a) trapped monolayer
def test_a_monolayer_study_above_a_plane_needs_its_height():
    """physics.height turns a plane boundary into the monolayer geometry of an in-plane model; it is required
    there, must be >= the radius, needs a plane boundary, and belongs to in-plane models only."""
    import particles

    text = (STUDIES / "abp2d_wall_trap_near.toml").read_text()
    st = S.parse_study(text)
    geo = st.geometry
    assert type(geo).__name__ == "PlaneMonolayer" and geo.height == 1.5
    wall = particles.Wall(1.0, 1 / (8 * math.pi))
    mob = wall.mobility_matrix(np.array([[0.0, 0.0, 1.5]]))
    assert geo.mu_t == pytest.approx(mob[0, 0], rel=1e-14) and geo.mu_r == pytest.approx(mob[5, 5], rel=1e-14)
    with pytest.raises(S.StudyError, match=r"missing key physics.height: model 'abp2d' moves in a plane"):
        S.parse_study(text.replace("height = 1.5\n", ""))
    with pytest.raises(S.StudyError, match=r"physics.height = 0.9 puts the centres below the sphere radius: allowed "
                                           r"physics.height >= physics.radius = 1.0"):
        S.parse_study(text, overrides={"physics.height": 0.9})
    with pytest.raises(S.StudyError, match=r"physics.height \(a monolayer above a plane boundary\) needs "
                                           r"physics.geometry = one of free_surface, interface, wall, got 'unbounded'"):
        S.parse_study(text, overrides={"physics.geometry": "unbounded"})
    fs = S.parse_study(text, overrides={"physics.geometry": "free_surface"}).geometry
    assert fs.mu_t > particles.Unbounded(1.0, 1 / (8 * math.pi)).mu_t > geo.mu_t  # the images' signs
    height3d = (STUDIES / "height3d_wall_passive.toml").read_text()
    with pytest.raises(S.StudyError, match=r"physics.height"):
        S.parse_study(height3d, overrides={"physics.height": 2.0})


WALL_TRAP_SMALL = {"ensemble.realizations": 6000, "ensemble.steps": 1600, "ensemble.dt": 5e-3,
                   "ensemble.sample_every": 400, "numerics.grid.shape": [32, 32, 16], "closure.name": "ideal"}


def test_a_trapped_monolayer_above_the_wall_moves_with_the_wall_mobilities(tmp_path):
    """(a) without pair hydrodynamics: the ideal ensemble at h = 1.5 b (8 trap relaxation times) reproduces the
    exact closed moments with D_T = kT mu_par(h), D_R = kT mu_rr(h) (35 % and 4 % below bulk) and the continuum
    on the same cells; the exact moments with the bulk mobilities are rejected by far (control). Measured:
    <r^2> = 6.479 +- 0.071 against 6.451 exact at h, 4.667 with the bulk mobilities (z = -25)."""
    from particles import exact

    st, vals, summary, series = run(tmp_path, "abp2d_wall_trap_near.toml", WALL_TRAP_SMALL)
    geo = st.geometry
    r2, se = summary["ensemble"]["values"]["r2"]
    want = exact.trap_moments(2, geo.mu_t, geo.mu_r, 2.0, geo.mu_t * 0.75)
    assert abs(r2 - 2 * want["x2"]) < 4 * se, (r2, se, 2 * want["x2"])
    bulk = exact.trap_moments(2, 4 / 3, 1.0, 2.0, 4 / 3 * 0.75)
    assert abs(r2 - 2 * bulk["x2"]) > 15 * se, (r2, se, 2 * bulk["x2"])
    c = summary["compare"]["values"]
    for marg in ("xy", "xtheta"):
        assert chi2_ok(c[marg]["chi2_per_dof"], c[marg]["cells"]), c[marg]


# ---------------------------------------------------------------------------------------------- 3D half space
def test_confined_dipoles_above_a_wall_from_a_study_file(tmp_path):
    """The 3D half-space model through the study layer: the one-body operator is the model's on particles.Wall
    (mu(z) at the faces), the mean field runs with the images; the wall changes the cloud against the same
    study in bulk fluid; a grid reaching below b is refused."""
    text = (STUDIES / "dipoles3d_wall.toml").read_text()
    quick = {"numerics.grid.shape": [10, 10, 10], "output.figures": False}
    st = S.parse_study(text, overrides=quick)
    assert type(st.geometry).__name__ == "Wall"
    eq = S.build_equation(st)
    assert eq.confinement.centre.tolist() == [0.0, 0.0, 4.5]
    vals = {}
    for geo in ("wall", "unbounded"):
        s = S.parse_study(text, overrides={**quick, "physics.geometry": geo})
        folder = R.ResultsFolder(tmp_path / geo, s)
        vals[geo] = R.run_continuum(s, folder, quiet=True)
    summary = (tmp_path / "wall" / "summary.txt").read_text()
    assert "bulk values; kT mu(z) above the wall" in summary
    w = json.loads((tmp_path / "wall" / "summary.json").read_text())["continuum"]["values"]
    u = json.loads((tmp_path / "unbounded" / "summary.json").read_text())["continuum"]["values"]
    assert abs(w["anisotropy"] - u["anisotropy"]) > 0.1, (w["anisotropy"], u["anisotropy"])
    with pytest.raises(S.StudyError, match=r"numerics.grid.z\[0\] = 0.5 is below the sphere radius"):
        S.parse_study(text, overrides={"numerics.grid.z": [0.5, 8.0]})
