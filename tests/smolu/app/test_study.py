"""Study files: schema validation (errors name the dotted key and the allowed range), model rules, and the
objects built from a study equal the ones built by hand."""

import pathlib

import numpy as np
import pytest

import particles
from particles import fields as F
from smolu.app import study as S
from smolu.models.abp2d import ABP2D, make_grid

STUDIES = sorted((pathlib.Path(__file__).parents[3] / "examples" / "studies").glob("*.toml"))

BASE = """
[study]
model = "abp2d"
[physics]
kT = 1.0
v0 = 2.0
[physics.trap]
stiffness = 0.75
[numerics.grid]
x = [-4.0, 4.0]
y = [-4.0, 4.0]
shape = [12, 12, 8]
"""


def parse(extra="", **overrides):
    return S.parse_study(BASE + extra, name="t", overrides=overrides)


def test_there_is_a_study_for_every_model_and_solver():
    models = {S.parse_study(p.read_text(), name=p.stem).model for p in STUDIES}
    assert models == set(S.MODELS)
    assert any("flagship_abp_trap" == p.stem for p in STUDIES)


@pytest.mark.parametrize("path", STUDIES, ids=lambda p: p.stem)
def test_example_studies_validate_and_build(path):
    """Each example study (full and quick sizes) validates, builds its grid and PDE, and passes the
    time-step and ensemble checks that run before anything is solved."""
    for quick in (False, True):
        st = S.load_study(path, quick=quick)
        grid = S.build_grid(st)
        eq = S.build_equation(st)
        assert tuple(grid.shape) == tuple(st["numerics"]["grid"]["shape"])
        if st["numerics"]["solver"] != "steady":
            tg = S.time_grid(st, eq, grid)
            assert tg["total"] * tg["dt"] == pytest.approx(st["numerics"]["t_end"], rel=1e-12)
            assert tg["dt"] <= eq.stable_dt(grid)
        if st["ensemble"] is not None:
            kw = S.ensemble_setup(st)
            assert kw["positions"].shape == (st["ensemble"]["realizations"], st["ensemble"]["particles"], 3)
        if quick:
            assert st.overrides and all(st.get(k) == v for k, v in st.overrides.items())


def test_defaults_and_the_built_equation_equal_a_hand_built_one():
    st = parse()
    assert st.name == "t" and st["numerics"]["solver"] == "steady" and st["closure"]["name"] == "ideal"
    assert st["physics"]["radius"] == 1.0 and st["physics"]["viscosity"] == pytest.approx(1 / (8 * np.pi))
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    grid = make_grid((-4, 4), (-4, 4), (12, 12, 8))
    want = ABP2D(fluid, kT=1.0, v0=2.0, fields=F.HarmonicTraps(0.75), scheme="central").steady_state(grid)
    got = S.build_equation(st).steady_state(S.build_grid(st))
    np.testing.assert_array_equal(got.data, want.data)


def test_gravity_is_a_force_along_minus_y_in_abp2d():
    text = BASE.replace("[physics.trap]\nstiffness = 0.75", "[physics.gravity]\nweight = 0.5")
    eq = S.build_equation(S.parse_study(text))
    pts = np.stack(np.meshgrid(np.linspace(-4, 4, 5), np.linspace(-4, 4, 5), [0.0], indexing="ij"), -1)
    force, _ = eq.forces_torques(pts, [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(force[..., :2], np.broadcast_to([0.0, -0.5], force.shape[:-1] + (2,)))
    assert not any(isinstance(f, F.HarmonicTraps) for f in eq.field_parts())  # no trap: k = 0


@pytest.mark.parametrize("extra, overrides, message", [
    ("", {"physics.kt": 1.0}, "unknown key physics.kt (did you mean 'kT'?)"),
    ("", {"physics.kT": -1.0}, "physics.kT = -1.0 is out of range: allowed 0 < kT"),
    ("", {"physics.kT": "hot"}, "physics.kT must be a number, got 'hot'"),
    ("", {"physics.radius": 0}, "physics.radius = 0.0 is out of range: allowed 0 < radius"),
    ("", {"physics.v0": float("inf")}, "physics.v0 = inf is out of range: allowed 0 <= v0"),
    ("", {"physics.trap.stiffness": True}, "physics.trap.stiffness must be a number, got True"),
    ("", {"numerics.grid.shape": [12, 2, 8]}, "numerics.grid.shape[1] = 2 is out of range: allowed 3 <= shape"),
    ("", {"numerics.grid.shape": [12, 12]}, "numerics.grid.shape must have 3 entries for model 'abp2d'"),
    ("", {"numerics.grid.shape": [12, 12.5, 8]}, "numerics.grid.shape[1] must be an integer"),
    ("", {"numerics.grid.x": [4.0, -4.0]}, "numerics.grid.x = [4.0, -4.0] must be increasing"),
    ("", {"numerics.solver": "rk4"}, "numerics.solver = 'rk4' is not allowed: choose one of steady, euler"),
    ("", {"numerics.solver": "euler"}, "missing key numerics.t_end"),
    ("", {"study.model": "abp3d"}, "study.model = 'abp3d' is not allowed: choose one of abp2d, height3d"),
    ("", {"numerics.grid.z": [0.0, 1.0]}, "numerics.grid.z is not used by model 'abp2d'"),
    ("", {"numerics.grid.periodic": [True, False]}, "a harmonic trap needs hard walls"),
    ("[ensemble]\nrealizations = 1\nsteps = 10\ndt = 0.001\n", {}, "ensemble.realizations = 1 is out of range: "
     "allowed 2 <= realizations"),
    ("[ensemble]\nsteps = 10\ndt = 0.001\n", {}, "missing key ensemble.realizations"),
    ("[physics.bottom_heavy]\nT0 = 1.0\n", {}, "[physics.bottom_heavy] is not part of model 'abp2d'"),
    ("[physics.slip]\nV2s = 1.0\n", {}, "[physics.slip] modes act only through hydrodynamic interactions"),
    ("[closure]\nname = \"hydro\"\n", {}, "closure.name = 'hydro' is not a registered closure: choose one of effective_speed, excluded_volume, ideal, mean_field"),
    ("[output]\nframes = 0\n", {}, "output.frames = 0 is out of range: allowed 1 <= frames"),
    ("[bogus]\nx = 1\n", {}, "unknown key bogus; valid keys in the top level: study, physics"),
    ("[physics.walls]\nstiffness = 1.0\nlow = 3.0\nhigh = 1.0\n", {}, "physics.walls.low = 3.0 must be < "
     "physics.walls.high = 1.0"),
    ("[physics.walls]\nstiffness = 1.0\nlow = 3.0\n", {}, "missing key physics.walls.high"),
    ("[quick]\n\"ensemble.realisations\" = 3\n", {}, "[quick] key 'ensemble.realisations' does not name a key"),
])
def test_bad_studies_name_the_key_and_the_allowed_range(extra, overrides, message):
    with pytest.raises(S.StudyError) as err:
        parse(extra, **overrides)
    assert message in str(err.value)


def test_all_errors_are_reported_at_once():
    with pytest.raises(S.StudyError) as err:
        parse(**{"physics.kT": -1.0, "physics.radius": -2.0, "physics.vo": 1.0})
    msg = str(err.value)
    assert "physics.kT" in msg and "physics.radius" in msg and "physics.vo" in msg


def test_model_rules():
    height = "[study]\nmodel = \"height3d\"\n[physics]\nkT = 1.0\n[numerics.grid]\nz = [0.0, 5.0]\nshape = [10, 6]\n"
    assert S.parse_study(height).model == "height3d"
    with pytest.raises(S.StudyError, match=r"\[physics.trap\] is not part of model 'height3d'"):
        S.parse_study(height + "[physics.trap]\nstiffness = 1.0\n")
    with pytest.raises(S.StudyError, match="'euler' is available for models 'abp2d', 'polar2d' only"):
        S.parse_study(height.replace("[numerics.grid]", "[numerics]\nsolver = \"euler\"\nt_end = 1.0\n"
                                                         "[numerics.grid]"))
    trap3d = "[study]\nmodel = \"trap3d\"\n[physics]\nkT = 1.0\n[numerics.grid]\nr_max = 5.0\nshape = [10, 6]\n"
    with pytest.raises(S.StudyError, match="model 'trap3d' needs"):
        S.parse_study(trap3d)
    with pytest.raises(S.StudyError, match="missing key numerics.grid.r_max"):
        S.parse_study(trap3d.replace("r_max = 5.0\n", "") + "[physics.trap]\nstiffness = 1.0\n")


def test_time_step_above_the_stability_bound_is_refused_before_running():
    st = parse("[numerics]\nsolver = \"euler\"\nt_end = 1.0\ndt = 10.0\n")
    eq, grid = S.build_equation(st), S.build_grid(st)
    with pytest.raises(S.StudyError, match=r"numerics.dt = 10 exceeds the explicit stability bound .* allowed "
                                           r"0 < dt <= "):
        S.time_grid(st, eq, grid)
    st = parse("[numerics]\nsolver = \"euler\"\nt_end = 1.0\n[output]\nframes = 4\n")
    tg = S.time_grid(st, eq, grid)
    # default dt: at most half the bound, shortened so that the frames land on steps
    assert tg["dt"] <= 0.5 * eq.stable_dt(grid) and tg["total"] % 4 == 0
    assert tg["total"] * tg["dt"] == pytest.approx(1.0, rel=1e-14)


def test_closure_table():
    ens = "[ensemble]\nrealizations = 10\nsteps = 10\ndt = 0.001\n"
    assert S.ensemble_setup(parse(ens + "[closure]\nname = \"ideal\"\n"))["realizations"] == 10
    st = parse(ens + "[closure]\nname = \"mean_field\"\nn_particles = 3\n")
    assert st["closure"]["n_particles"] == 3 and st["closure"]["realizations"] == 10000  # default filled in
    with pytest.raises(S.StudyError, match="closure.name"):
        parse(ens + "[closure]\nname = \"percus_yevick\"\n")
    with pytest.raises(S.StudyError, match="closure.n_particles"):
        parse(ens + "[closure]\nname = \"mean_field\"\nn_particles = 1\n")


def test_overrides_and_quick():
    assert S.parse_value("[24, 24, 12]") == [24, 24, 12] and S.parse_value("1e-3") == 1e-3
    assert S.parse_value("true") is True and S.parse_value("upwind") == "upwind"
    st = S.parse_study(BASE + "[quick]\n\"numerics.grid.shape\" = [6, 6, 4]\n", quick=True,
                       overrides={"physics.kT": 2.0})
    assert st["numerics"]["grid"]["shape"] == [6, 6, 4] and st["physics"]["kT"] == 2.0
    assert st.overrides == {"numerics.grid.shape": [6, 6, 4], "physics.kT": 2.0}
    # identity for resuming: overrides change it, the output table does not
    assert parse().physics_json() != parse(**{"physics.kT": 2.0}).physics_json()
    assert parse().physics_json() == parse("[output]\nfolder = \"elsewhere\"\nfigures = false\n").physics_json()
    with pytest.raises(S.StudyError, match="not valid TOML"):
        S.parse_study("[study\nmodel = 1")


def test_schema_text_lists_every_key():
    text = S.schema_text()

    def keys(spec, path):
        for k, v in spec.items():
            if isinstance(v, dict):
                yield from keys(v, f"{path}.{k}" if path else k)
            else:
                yield path, k

    for table, key in keys(S.SCHEMA, ""):
        section = text.split(f"[{table}]\n", 1)[1]
        assert f"  {key} (" in section.split("\n[", 1)[0], (table, key)


def test_chiral_rotation_reaches_the_particles_as_a_self_rotation():
    """omega (rotation about the plane normal) must turn p in the ensemble: free chiral ABPs have
    <p(t)> = exp(-D_R t) (cos omega t, sin omega t) for p(0) = x (a self-rotation ws p would not turn p)."""
    from particles.brownian.integrators import make_ideal_integrator

    text = BASE.replace("[physics.trap]\nstiffness = 0.75", "").replace("v0 = 2.0", "v0 = 0.0\nomega = 1.5")
    st = S.parse_study(text + "[ensemble]\nrealizations = 20000\nsteps = 500\ndt = 0.002\n")
    kw = S.ensemble_setup(st)
    init, step = make_ideal_integrator(kw["fluid"], kT=1.0, dt=2e-3, v0=kw["v0"], omega=kw["omega"], fields=kw["fields"],
                                       plane=kw["plane"])
    state = step(init(np.zeros((1, 3)), [[1.0, 0, 0]], realizations=20000, seed=4), 500)
    t, d_r = 1.0, kw["fluid"].mu_r
    want = np.exp(-d_r * t) * np.array([np.cos(1.5 * t), np.sin(1.5 * t)])
    p = state.orientations[:, 0, :2]
    se = p.std(axis=0) / np.sqrt(len(p))
    assert np.all(np.abs(p.mean(axis=0) - want) < 5 * se)  # 5 standard errors (O(dt) bias is ~1e-3 smaller)


def test_missing_file_and_not_a_table():
    with pytest.raises(S.StudyError, match="does not exist"):
        S.load_study("/nonexistent/study.toml")
    with pytest.raises(S.StudyError, match="physics must be a table"):
        S.parse_study("physics = 1\n[study]\nmodel = \"abp2d\"\n")


def test_the_new_models_are_built_from_their_studies_as_by_hand():
    """harmonic3d and dipoles3d studies build the same model, grid and steady state as the library calls."""
    from closures import registry
    from smolu.models.dipoles3d import ConfinedDipoles3D
    from smolu.models.harmonic3d import ABPHarmonic3D

    studies = pathlib.Path(__file__).parents[3] / "examples" / "studies"
    st = S.load_study(studies / "harmonic3d_trap.toml", quick=True)
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    eq = ABPHarmonic3D(fluid, kT=1.0, v0=1.0, fields=F.HarmonicTraps(0.75, [0.0, 0.0, 0.0]), scheme="upwind", L=2)
    grid = ABPHarmonic3D.make_grid([(-3.5, 3.5)] * 3, (7, 7, 7))
    assert S.build_grid(st) == grid
    np.testing.assert_array_equal(S.build_equation(st).steady_state(S.build_grid(st)).data,
                                  eq.steady_state(grid).data)

    st = S.load_study(studies / "dipoles3d_confined.toml", quick=True)
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (6 * np.pi))
    eq = ConfinedDipoles3D(fluid, kT=1.0, fields=F.SphericalConfinement(4.0, 2.0), slip={"V2s": 1.0},
                           closure=registry.get("mean_field", n_particles=20))
    grid = ConfinedDipoles3D.make_grid([(-6.0, 6.0)] * 3, (12, 12, 12))
    assert S.build_grid(st) == grid
    model = S.build_equation(st)
    np.testing.assert_array_equal(st.adapter.solve_steady(st, model, grid).data, eq.steady_state(grid, mass=20).data)


@pytest.mark.parametrize("change, message", [
    (("radius = 4.0", "r2 = 4.0"), "missing key physics.confinement.radius"),
    (("form = \"smooth\"", "form = \"paper\""), "physics.confinement.form = 'paper' needs physics.confinement.r_max"),
    (("name = \"mean_field\"", "name = \"ideal\""), "[physics.slip] modes of model 'dipoles3d' act through the pair"),
    (("[physics.slip]", "[physics.trap]\nstiffness = 1.0\n[physics.slip]"),
     "[physics.trap] is not part of model 'dipoles3d'"),
    (("[physics.confinement]", "[physics.walls]\nstiffness = 1.0\nlow = 0.0\nhigh = 1.0\n[physics.confinement]"),
     "[physics.walls] is not part of model 'dipoles3d'"),
    (("shape = [20, 20, 20]", "shape = [20, 20]"), "numerics.grid.shape must have 3 entries for model 'dipoles3d'"),
])
def test_the_dipoles_study_rules(change, message):
    import re

    text = (pathlib.Path(__file__).parents[3] / "examples" / "studies" / "dipoles3d_confined.toml").read_text()
    text = re.sub(r"shape = \[(\d+), \1, \1\]", "shape = [20, 20, 20]", text, count=1)  # whatever the shipped grid
    assert change[0] in text
    with pytest.raises(S.StudyError) as err:
        S.parse_study(text.replace(*change))
    assert message in str(err.value)


def test_study_builds_its_geometry_once():
    st = parse()
    assert st.geometry is st.geometry is S.build_fluid(st)
    assert S.build_equation(st).geometry is st.geometry


def test_time_dependent_traps_reach_both_sides_and_their_rules():
    """[physics.trap] velocity / switch_period build one time-dependent field for the continuum and the
    particles; a steady solver, on_fraction without a period and models without time evolution are refused."""
    from particles import fields as F

    ev = "[numerics]\nsolver = \"euler\"\nt_end = 1.0\n[ensemble]\nrealizations = 10\nsteps = 10\ndt = 0.01\n"
    st = S.parse_study(BASE.replace("stiffness = 0.75", "stiffness = 0.75\nswitch_period = 2.0\non_fraction = 0.25")
                       + ev, name="t")
    eq = S.build_equation(st)
    particle_field = S.ensemble_setup(st)["fields"]
    assert eq.time_dependent and particle_field.time_dependent
    (sw,) = F.components(particle_field)
    assert isinstance(sw, F.Switched) and sw.schedule(0.4) == 1.0 and sw.schedule(0.6) == 0.0
    dragged = S.parse_study(BASE.replace("stiffness = 0.75", "stiffness = 0.75\nvelocity = [0.5, -0.25]") + ev,
                            name="t")
    (trap,) = F.components(S.build_equation(dragged).fields)
    np.testing.assert_allclose(trap.centres_at(2.0), [1.0, -0.5, 0.0])
    with pytest.raises(S.StudyError, match="has no steady state"):
        S.parse_study(BASE.replace("stiffness = 0.75", "stiffness = 0.75\nvelocity = [0.5, 0.0]"), name="t")
    with pytest.raises(S.StudyError, match="on_fraction needs physics.trap.switch_period"):
        S.parse_study(BASE.replace("stiffness = 0.75", "stiffness = 0.75\non_fraction = 0.5") + ev, name="t")
    trap3d = "[study]\nmodel = \"trap3d\"\n[physics]\nkT = 1.0\n[physics.trap]\nstiffness = 1.0\nswitch_period = 1.0\n" \
             "[numerics.grid]\nr_max = 6.0\nshape = [8, 4]\n"
    with pytest.raises(S.StudyError, match="switch_period"):
        S.parse_study(trap3d, name="t")


# ---------------------------------------------------------------------------------------------- geometries
HEIGHT = """
[study]
model = "height3d"
[physics]
kT = 1.0
v0 = 1.0
[physics.gravity]
weight = 0.75
[numerics.grid]
z = [1.0, 9.0]
shape = [16, 6]
"""
PLANE = "wall" if "wall" in particles.geometry.names() else "free_surface"


def test_geometry_default_is_unbounded_and_unchanged():
    st = S.parse_study(HEIGHT)
    assert st["physics"]["geometry"] == "unbounded" and st["physics"]["viscosity_ratio"] is None
    eq = S.build_equation(st)
    eq.steady_state(S.build_grid(st))
    assert type(st.geometry) is particles.Unbounded and "_coefficient_cache" not in eq.__dict__  # the closed form


@pytest.mark.parametrize("name", [n for n in particles.geometry.names() if not particles.geometry.get(n).uniform])
def test_geometry_key_builds_the_plane_geometry_once(name):
    """physics.geometry names the registered geometry that Study.geometry builds once; the model gets it, with
    [physics.slip] acting in the continuum (the lone swimmer's image), and equals the hand-built model."""
    from smolu.models.height3d import ABPHeight3D, make_height_grid

    cls = particles.geometry.get(name)
    ratio = "viscosity_ratio" in __import__("inspect").signature(cls).parameters
    text = HEIGHT.replace("v0 = 1.0", f"v0 = 1.0\ngeometry = \"{name}\"" + ("\nviscosity_ratio = 2.0" if ratio else ""))
    st = S.parse_study(text + "[physics.slip]\nV2s = 0.5\n")
    geo = st.geometry
    assert type(geo) is cls and geo is st.geometry and geo.radius == 1.0 and not geo.uniform
    eq = S.build_equation(st)
    assert eq.geometry is geo and eq.slip == {"V2s": 0.5}
    kw = dict(viscosity_ratio=2.0) if ratio else {}
    hand = ABPHeight3D(cls(radius=1.0, viscosity=1 / (8 * np.pi), **kw), kT=1.0, v0=1.0, fields=F.Gravity(0.75),
                       slip={"V2s": 0.5})
    grid = make_height_grid((1.0, 9.0), (16, 6))
    assert S.build_grid(st) == grid
    np.testing.assert_array_equal(eq.steady_state(grid).data, hand.steady_state(grid).data)


@pytest.mark.parametrize("change, message", [
    ({"physics.geometry": "periodic"}, "physics.geometry = 'periodic' (a periodic box) is not available in study "
                                       "files yet"),
    ({"physics.geometry": "wal"}, "physics.geometry = 'wal' is not a known geometry: choose one of "
                                  + ", ".join(particles.geometry.names())),
    ({"physics.geometry": "unbounded", "physics.viscosity_ratio": 2.0},
     "physics.viscosity_ratio is used only by physics.geometry"),
    ({"physics.geometry": "free_surface", "physics.viscosity_ratio": 1.0}, "not by 'free_surface': remove it"),
    ({"physics.viscosity_ratio": -1.0}, "physics.viscosity_ratio = -1.0 is out of range: allowed 0 <= viscosity_ratio"),
    ({"physics.viscosity_ratio": float("nan")}, "physics.viscosity_ratio must not be NaN"),
    ({"physics.geometry": "free_surface", "numerics.grid.z": [0.0, 9.0]},
     "numerics.grid.z = [0.0, 9.0] must start at z >= physics.radius = 1 above the boundary of physics.geometry = "
     "'free_surface'"),
])
def test_geometry_errors_name_the_key(change, message):
    with pytest.raises(S.StudyError) as err:
        S.parse_study(HEIGHT, overrides=change)
    assert message in str(err.value)


@pytest.mark.skipif("interface" not in particles.geometry.names(), reason="particles.FluidInterface not there yet")
def test_interface_needs_a_viscosity_ratio_and_takes_inf():
    with pytest.raises(S.StudyError, match="missing key physics.viscosity_ratio"):
        S.parse_study(HEIGHT, overrides={"physics.geometry": "interface"})
    st = S.parse_study(HEIGHT, overrides={"physics.geometry": "interface", "physics.viscosity_ratio": float("inf")})
    assert st.geometry.viscosity_ratio == float("inf")


@pytest.mark.parametrize("path", [p for p in STUDIES if not p.stem.startswith("height3d") and "geometry" not in
                                  p.read_text()], ids=lambda p: p.stem)
def test_models_with_bulk_mobilities_refuse_a_plane_boundary(path):
    """Every model whose continuum has bulk mobilities (trap3d, harmonic3d, fixed3d) refuses a
    position-dependent geometry instead of silently using mu_T, mu_R; an in-plane model (abp2d) asks for the
    height of its plane above the boundary (physics.height: the monolayer geometry)."""
    text = path.read_text()
    model = S.parse_study(text).model
    with pytest.raises(S.StudyError) as err:
        S.parse_study(text, overrides={"physics.geometry": PLANE})
    if model == "dipoles3d":  # it takes mu(z) and the images; this grid reaches through the boundary
        assert "numerics.grid.z[0] = -6.0 is below the sphere radius: above a plane boundary" in str(err.value)
        return
    if model == "abp2d":
        assert f"missing key physics.height: model 'abp2d' moves in a plane, so physics.geometry = '{PLANE}'" in \
            str(err.value)
        return
    assert (f"physics.geometry = '{PLANE}' (position-dependent mobilities) is not available for model '{model}'"
            in str(err.value)) and "models that take it: height3d, dipoles3d" in str(err.value)


PLUGIN = '''
import dataclasses
import numpy as np
from closures import registry


@dataclasses.dataclass(frozen=True)
class Soft(registry.Closure):
    name = "soft_test_closure"
    width: float = 0.5
    n_particles: int | None = None

    def g(self, r, b):
        return 0.5 * (1 + np.tanh((np.asarray(r, float) - 2 * b) / (self.width * b)))
'''


def test_a_users_closure_from_a_study_file(tmp_path, monkeypatch):
    """closure.plugin loads and registers a user's Closure subclass; the confined dipoles use it in their pair term
    (a different density from the mean field's); bad plugins, unknown names and models without a continuum pair
    term are refused naming the key."""
    from closures import registry

    monkeypatch.setattr(registry, "_REGISTRY", dict(registry._REGISTRY))  # the plugin's closure leaves with the test
    plugin = tmp_path / "my_closures.py"
    plugin.write_text(PLUGIN)
    text = (pathlib.Path(__file__).parents[3] / "examples" / "studies" / "dipoles3d_confined.toml").read_text()
    text = text.replace('name = "mean_field"', f'name = "soft_test_closure"\nplugin = "{plugin}:Soft"')
    st = S.parse_study(text, quick=True)
    model = S.build_equation(st)
    assert type(model.closure).__name__ == "Soft" and model.closure.n_particles == st["closure"]["n_particles"]
    grid = S.build_grid(st)
    soft = st.adapter.solve_steady(st, model, grid)
    mf = S.parse_study(text.replace('name = "soft_test_closure"', 'name = "mean_field"'), quick=True)
    mean_field = mf.adapter.solve_steady(mf, S.build_equation(mf), grid)
    assert np.abs(soft.data - mean_field.data).max() > 1e-6 * soft.data.max()
    with pytest.raises(S.StudyError, match="is not a subclass of closures.registry.Closure"):
        S.parse_study(text.replace(":Soft", ":np"))
    with pytest.raises(S.StudyError, match="does not exist"):
        S.parse_study(text.replace(str(plugin), str(tmp_path / "missing.py")))
    with pytest.raises(S.StudyError, match=r"closure.name = 'mean_fild' is not a registered closure.*mean_field"):
        S.parse_study(text.replace('name = "soft_test_closure"', 'name = "mean_fild"'))
    with pytest.raises(S.StudyError, match="model 'abp2d' takes only 'ideal' or 'mean_field'"):
        S.parse_study(BASE + '[closure]\nname = "wca"\n')
