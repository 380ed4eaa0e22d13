"""Generic tests over the registry of integrator kinds: one signature, one state, one error; and the
generic (numpy-field) path of the ideal integrator against the compiled one and against exact means."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

import particles
import particles.fields as F
from particles.brownian import integrators as I
from particles.brownian.integrators import KINDS, EnsembleState, SimulationError, make_ideal_integrator, make_integrator

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (6 * np.pi))  # mu_T = 1, mu_R = 3/4
M, N = 3, 2

#: per kind: a field it carries, its kind-specific keywords, a field it refuses, a slip mode it refuses
SETUP = {
    "ideal": dict(field=F.HarmonicTraps(1.0), extra={}, bad_field=F.WCA(1.0, 2.0), bad_slip="V2s"),
    "hydrodynamic": dict(field=F.HarmonicTraps(1.0), extra=dict(noise="cholesky"), bad_field="a trap",
                         bad_slip="V5s"),
    "monolayer": dict(field=F.HarmonicTraps(1.0), extra=dict(drift=True), bad_field=F.BottomHeavy(1.0),
                      bad_slip="V5s"),
    "fixed_orientation": dict(field=F.SphericalConfinement(4.0, 1.0), extra=dict(orientation=(0.0, 0.0, 1.0)),
                              bad_field=F.HarmonicTraps(1.0), bad_slip="V3t"),
    "steric": dict(field=F.WCA(1.0, 2.0) + F.HarmonicTraps(300.0, centres=[[-1.5, 0, 0], [1.5, 0, 0]]), extra={},
                   bad_field=F.SoftWalls(1.0, 0.0, 5.0), bad_slip="V2s"),
}
#: the geometry of each kind where it is not FLUID (the steric kind needs a periodic box)
GEOMETRY = {"steric": particles.Periodic(1.0, 1 / (6 * np.pi), box=10.0)}


def _config(kind):
    """(M, N, 3) positions and orientations the kind accepts (in z = 0 for the monolayer, p = z for fixed)."""
    pos = np.zeros((M, N, 3))
    pos[:, :, 0] = [-1.5, 1.5]
    pos[:, :, 1] = np.arange(M)[:, None] * 0.1
    if kind == "fixed_orientation":
        ori = np.broadcast_to([0.0, 0.0, 1.0], pos.shape).copy()
    else:
        th = np.linspace(0.3, 2.0, M * N).reshape(M, N)
        ori = np.stack([np.cos(th), np.sin(th), np.zeros_like(th)], -1)
    return pos, ori


def test_registry():
    assert set(KINDS) == {"ideal", "hydrodynamic", "monolayer", "fixed_orientation", "steric"}
    assert KINDS["ideal"] is make_ideal_integrator
    with pytest.raises(ValueError, match="kind must be one of"):
        make_integrator("brownian", FLUID, kT=1.0, dt=1e-3)


@pytest.mark.parametrize("kind", list(KINDS))
def test_one_signature(kind):
    """Every kind takes the geometry and the common keywords with the same defaults, and runs with them."""
    params = inspect.signature(KINDS[kind]).parameters
    names = list(params)
    assert names[0] == "geometry"
    for name, default in (("v0", 0.0), ("omega", 0.0), ("slip", None), ("fields", None), ("max_jump", None)):
        assert params[name].kind is inspect.Parameter.KEYWORD_ONLY and params[name].default == default, name
    for name in ("kT", "dt"):
        assert params[name].kind is inspect.Parameter.KEYWORD_ONLY and params[name].default is inspect.Parameter.empty
    s = SETUP[kind]
    init, step = make_integrator(kind, GEOMETRY.get(kind, FLUID), kT=0.5, dt=1e-3, v0=0.3, omega=0.0, slip=None,
                                 fields=s["field"], max_jump=1.0, **s["extra"])
    pos, ori = _config(kind)
    state = init(pos, ori, realizations=None, seed=2, first=0)
    assert isinstance(state, EnsembleState) and state.positions.shape == (M, N, 3) and len(state.rng) == M
    out = step(state, 4)
    assert out is state and state.step == 4 and state.time == pytest.approx(4e-3, rel=1e-15)
    assert np.all(np.isfinite(state.positions)) and not np.array_equal(state.positions, pos)


@pytest.mark.parametrize("kind", list(KINDS))
def test_one_error(kind):
    """A too-large step of particle 1 of realization 1 in the second chunk: that realization keeps its state
    from before the failing step, the others complete the chunk (as in a run without the failure), state.step
    advances by n_steps, and the error names the absolute step, the realization and the particle."""
    s = SETUP[kind]
    kw = dict(kT=0.5, dt=1e-3, fields=s["field"], **s["extra"])
    pos, ori = _config(kind)
    init, step = make_integrator(kind, GEOMETRY.get(kind, FLUID), **kw)
    ref = step(init(pos, ori, seed=7), 3)
    step(ref, 5)
    state = step(init(pos, ori, seed=7), 3)
    if kind == "steric":  # wrapped positions: 5 away from its (minimum-image) trap centre, 1.5 kT... per step
        state.positions[1, 1, 0] += 5.0
    else:
        state.positions[1, 1, 0] = 1e4  # the restoring force moves it far more than max_jump = radius in one step
    before = state.positions[1].copy()
    before_ori = state.orientations[1].copy()
    with pytest.raises(SimulationError) as err:
        step(state, 5)
    e = err.value
    assert (e.step, e.realization, e.particle, e.reason) == (3, 1, 1, "jump")
    assert e.state is state and state.step == 8
    np.testing.assert_array_equal(state.positions[1], before)  # nothing of the failing step applied, particle 0 too
    if kind != "monolayer":  # (the monolayer stores angles: its orientations are rebuilt from them)
        np.testing.assert_array_equal(state.orientations[1], before_ori)
    for r in (0, 2):  # the other realizations completed the chunk, exactly as without the failure
        np.testing.assert_array_equal(state.positions[r], ref.positions[r])
    assert "max_jump" in str(e) and "at step 3, particle 1, realization 1" in str(e)


@pytest.mark.parametrize("kind", list(KINDS))
def test_bad_input_names_the_parameter(kind):
    s = SETUP[kind]
    geo = GEOMETRY.get(kind, FLUID)
    with pytest.raises(ValueError, match="dt"):
        make_integrator(kind, geo, kT=1.0, dt=0.0, **s["extra"])
    with pytest.raises(ValueError, match="dt"):
        make_integrator(kind, geo, kT=1.0, dt=-1e-3, **s["extra"])
    with pytest.raises(ValueError, match="kT"):
        make_integrator(kind, geo, kT=-1.0, dt=1e-3, **s["extra"])
    with pytest.raises(ValueError, match="v0"):
        make_integrator(kind, geo, kT=1.0, dt=1e-3, v0=np.inf, **s["extra"])
    with pytest.raises(ValueError, match="max_jump"):
        make_integrator(kind, geo, kT=1.0, dt=1e-3, max_jump=0.0, **s["extra"])
    with pytest.raises(ValueError, match="fields"):
        make_integrator(kind, geo, kT=1.0, dt=1e-3, fields=s["bad_field"], **s["extra"])
    with pytest.raises(ValueError, match=s["bad_slip"]):
        make_integrator(kind, geo, kT=1.0, dt=1e-3, slip={s["bad_slip"]: 0.5}, **s["extra"])


def test_slip_refusal_lists_the_supported_modes():
    with pytest.raises(ValueError, match=r"V3t.*\['V2s', 'V4a'\]"):
        make_integrator("fixed_orientation", FLUID, kT=1.0, dt=1e-3, slip={"V3t": 1.0})
    with pytest.raises(ValueError, match="unknown mode 'V5s'"):
        make_integrator("monolayer", FLUID, kT=1.0, dt=1e-3, slip={"V5s": 1.0})
    with pytest.raises(ValueError, match="fields:.*supported: HarmonicTraps with one centre or one per particle"):
        make_integrator("monolayer", FLUID, kT=1.0, dt=1e-3, fields=F.BottomHeavy(1.0))
    init, _ = make_integrator("monolayer", FLUID, kT=1.0, dt=1e-3, fields=F.HarmonicTraps(1.0, [[0, 0, 0], [4.0, 0, 0]]))
    with pytest.raises(ValueError, match="one trap per particle, got 2 traps for 3 particles"):
        init(np.array([[0, 0, 0], [4.0, 0, 0], [8.0, 0, 0]]), np.tile([1.0, 0, 0], (3, 1)), realizations=2)
    with pytest.raises(ValueError, match="fields:.*supported: SphericalConfinement"):
        make_integrator("fixed_orientation", FLUID, kT=1.0, dt=1e-3, fields=F.ConstantForce([1.0, 0, 0]))


# ---------------------------------------------------------------------------------------------- generic path


class Opaque(F.Field):
    """A field the compiled kernel does not recognise (forces the generic path), delegating to ``inner``."""

    def __init__(self, inner):
        self.inner = inner
        self.stiffness, self.angular_stiffness = inner.stiffness, inner.angular_stiffness

    def forces_torques(self, positions, orientations, t=0.0):
        return self.inner.forces_torques(positions, orientations, t)


@pytest.mark.parametrize("plane", [None, (0.0, 0.0, 1.0)])
def test_generic_path_equals_the_compiled_path(plane):
    """The same static field through numpy forces + the compiled update gives the compiled trajectory (same
    random streams), to round-off: numpy sums the parts of the field (observed: bitwise equal for these
    fields, whose sums commute; 1e-11 allowed over 300 steps for sums in another order)."""
    field = (F.HarmonicTraps(1.5, [[0.5, -0.2, 0.0]]) + F.ConstantForce([0.2, -0.1, 0.0])
             + F.ConstantTorque([0.0, 0.0, 0.3]))
    if plane is None:
        field = field + F.BottomHeavy(0.8) + F.HarmonicWall(20.0, height=-1.0)
    rng = np.random.default_rng(0)
    pos = rng.normal(size=(6, 4, 3))
    if plane is not None:
        pos[..., 2] = 0.0
        th = rng.uniform(0, 2 * np.pi, (6, 4))
        ori = np.stack([np.cos(th), np.sin(th), 0 * th], -1)
    else:
        ori = rng.normal(size=(6, 4, 3))
    runs = []
    for f in (field, Opaque(field)):
        init, step = make_ideal_integrator(FLUID, kT=0.7, dt=2e-3, v0=1.2, omega=0.4, fields=f, plane=plane)
        st = init(pos, ori, seed=9)
        step(st, 100)
        step(st, 200)
        runs.append(st)
    a, b = runs
    np.testing.assert_array_equal(a.rng, b.rng)  # the same random streams, drawn the same number of times
    np.testing.assert_allclose(b.positions, a.positions, rtol=0, atol=1e-11)
    np.testing.assert_allclose(b.orientations, a.orientations, rtol=0, atol=1e-11)
    assert a.step == b.step == 300


@pytest.mark.slow
def test_trap_moving_at_constant_velocity_lags_by_u_over_mu_k():
    """A passive sphere in a trap moving at velocity u: the steady lag is <x - u t> = -u/(mu_T k) (exact also
    for Euler-Maruyama: d_{n+1} = (1 - mu_T k dt) d_n - u dt). kT = 0: to round-off after the transient;
    kT = 1: the mean over 4000 realizations within 4 standard errors."""
    k, u, dt = 2.0, 0.5, 1e-2
    trap = F.HarmonicTraps(k, centres=lambda t: np.array([u * t, 0.0, 0.0]))
    lag = -u / (FLUID.mu_t * k)
    init, step = make_ideal_integrator(FLUID, kT=0.0, dt=dt, fields=trap)
    st = step(init(np.zeros((1, 3)), [[1.0, 0, 0]], seed=0), 1500)  # transient (1 - 0.02)^1500 ~ 7e-14
    assert st.positions[0, 0, 0] - u * st.time == pytest.approx(lag, rel=1e-9)
    init, step = make_ideal_integrator(FLUID, kT=1.0, dt=dt, fields=trap, max_jump=5.0)
    st = step(init(np.zeros((1, 3)), [[1.0, 0, 0]], realizations=4000, seed=1), 1000)
    d = st.positions[:, 0, 0] - u * st.time
    assert abs(d.mean() - lag) < 4 * d.std(ddof=1) / np.sqrt(d.size)
    assert st.positions[:, 0, 1].std() == pytest.approx(np.sqrt(1.0 / k), rel=0.05)  # the trap holds in y


def test_trap_switched_off_lets_x2_grow_by_2_d_t():
    """Particles at the origin in a trap (on for steps 0..200), then off: at the end <|x|^2> per axis is the
    Euler-Maruyama variance after 201 trapped steps plus 2 D t_off (D = kT mu_T)."""
    k, dt, kT, m = 4.0, 1e-3, 1.0, 20000
    trap = F.Switched(F.HarmonicTraps(k), lambda t: 1.0 if t < 0.2005 else 0.0)
    init, step = make_ideal_integrator(FLUID, kT=kT, dt=dt, fields=trap, max_jump=5.0)
    st = init(np.zeros((1, 3)), [[1.0, 0, 0]], realizations=m, seed=3)
    step(st, 150)
    step(st, 350)  # the switch falls inside a chunk
    a = 1 - FLUID.mu_t * k * dt
    d = kT * FLUID.mu_t
    var_on = 2 * d * dt * (1 - a ** (2 * 201)) / (1 - a**2)
    want = var_on + 2 * d * (500 - 201) * dt
    x2 = st.positions[:, 0, :] ** 2
    se = x2.std(ddof=1) / np.sqrt(x2.size)
    assert abs(x2.mean() - want) < 4 * se
    assert abs(want - var_on) > 10 * se  # (the free growth is resolved)


def test_user_potential_and_soft_fields_run_in_the_generic_path():
    """A user Potential U = k r^2/2 with its exact force is the trap, to round-off; SphericalConfinement
    (smooth) and time-dependent fields are accepted; pair fields are refused."""
    k = 1.5
    pot = F.Potential(lambda r: 0.5 * k * (r**2).sum(-1), force=lambda r: -k * r, stiffness=k)
    pos = np.random.default_rng(1).normal(size=(4, 3, 3))
    ori = np.broadcast_to([1.0, 0, 0], pos.shape)
    runs = []
    for f in (F.HarmonicTraps(k), pot):
        init, step = make_ideal_integrator(FLUID, kT=1.0, dt=1e-3, v0=0.5, fields=f)
        runs.append(step(init(pos, ori, seed=4), 200).positions)
    np.testing.assert_allclose(runs[1], runs[0], rtol=0, atol=1e-12)
    init, step = make_ideal_integrator(FLUID, kT=1.0, dt=1e-3, fields=F.SphericalConfinement(2.0, 3.0))
    st = step(init(pos, ori, seed=4), 50)
    assert np.all(np.isfinite(st.positions))
    with pytest.raises(ValueError, match="not a one-body field"):
        make_ideal_integrator(FLUID, kT=1.0, dt=1e-3, fields=Opaque(F.HarmonicTraps(1.0)) + F.WCA(1.0, 2.0))
    with pytest.raises(ValueError, match="too large for the fields"):
        make_ideal_integrator(FLUID, kT=1.0, dt=1.0, fields=pot)


def test_generic_path_failure_semantics():
    """The generic path fails like the compiled one: realization 0 stops before its failing step (absolute
    index), the others complete the chunk."""
    trap = F.HarmonicTraps(1.0, centres=lambda t: np.array([0.0, 0.0, 0.0]) if t < 0.0045 else np.array([1e4, 0, 0]))
    init, step = make_ideal_integrator(FLUID, kT=0.1, dt=1e-3, fields=trap)
    st = init(np.zeros((3, 2, 3)), [[1.0, 0, 0]] * 2, seed=0)
    step(st, 2)
    with pytest.raises(SimulationError) as err:
        step(st, 6)  # steps 2..7; the centre jumps away at step 5 (t = 5e-3)
    assert (err.value.step, err.value.realization, err.value.particle, err.value.reason) == (5, 0, 0, "jump")
    assert st.step == 8
    assert np.all(np.abs(st.positions) < 1.0)  # every realization stopped before the far centre pulled it


def test_hydrodynamic_fields_see_the_time():
    """The hydrodynamic integrator evaluates the fields at t = state.time: one sphere in a moving trap lags
    by -u/(mu_T k) (kT = 0, after the transient)."""
    from particles.brownian.hydro import make_hydrodynamic_integrator

    k, u, dt = 1.0, 0.3, 2e-2
    trap = F.HarmonicTraps(k, centres=lambda t: np.array([u * t, 0.0, 0.0]))
    init, step = make_hydrodynamic_integrator(FLUID, kT=0.0, dt=dt, fields=trap)
    st = step(init(np.zeros((1, 3)), [[1.0, 0, 0]], seed=0), 1500)  # (1 - 0.02)^1500 ~ 7e-14
    assert st.positions[0, 0, 0] - u * st.time == pytest.approx(-u / (FLUID.mu_t * k), rel=1e-9)


def test_chiral_rotation_in_a_plane():
    """omega in a plane turns p about the normal at the rate omega (kT = 0: exactly omega t), in the ideal,
    monolayer and hydrodynamic kinds; in 3D Omega^A = omega p leaves p unchanged."""
    w, dt, n = 1.3, 1e-3, 400
    p0 = np.array([[[1.0, 0.0, 0.0]]])
    for kind in ("ideal", "monolayer", "hydrodynamic"):
        extra = dict(plane=(0.0, 0.0, 1.0)) if kind != "monolayer" else {}
        init, step = make_integrator(kind, FLUID, kT=0.0, dt=dt, omega=w, **extra)
        st = step(init(np.zeros((1, 1, 3)), p0, seed=0), n)
        th = np.arctan2(st.orientations[0, 0, 1], st.orientations[0, 0, 0])
        assert th == pytest.approx(w * n * dt, rel=1e-12), kind
    for kind in ("ideal", "hydrodynamic"):
        init, step = make_integrator(kind, FLUID, kT=0.0, dt=dt, omega=w)
        st = step(init(np.zeros((1, 1, 3)), p0, seed=0), n)
        np.testing.assert_allclose(st.orientations[0, 0], [1.0, 0, 0], atol=1e-14)


def test_state_copy_and_error_pickle():
    import pickle

    from particles.brownian.hydro import make_hydrodynamic_integrator

    init, step = make_hydrodynamic_integrator(FLUID, kT=1.0, dt=1e-3)
    st = init(np.zeros((1, 3)), [[1.0, 0, 0]], realizations=2, seed=0)
    cp = st.copy()
    step(st, 3)
    step(cp, 3)
    np.testing.assert_array_equal(st.positions, cp.positions)  # the copy owns independent, equal streams
    err = SimulationError("msg", cp, step=3, realization=1, particle=0, reason="nan")
    back = pickle.loads(pickle.dumps(err))
    assert (back.step, back.realization, back.particle, back.reason, str(back)) == (3, 1, 0, "nan", "msg")
    np.testing.assert_array_equal(back.state.positions, cp.positions)
    assert I.SLIP_MODES == ("V2s", "V3t", "V3a", "V3s", "V4a")
