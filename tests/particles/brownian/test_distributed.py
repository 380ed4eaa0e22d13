"""Ensembles on Dask equal the serial run bit for bit (ideal and hydrodynamic paths, any chunking),
checkpoints per chunk interoperate with serial checkpoints, sweeps keep input order, bad input."""

import distributed
import numpy as np
import pytest

import particles
from particles import fields as F
from particles.brownian.distributed import (chunk_bounds, chunk_checkpoint_path, product_grid,
                                            run_ensemble_distributed, sweep)
from particles.brownian.ensemble import read_checkpoint, run_hydro_ensemble, run_ideal_ensemble
from particles.brownian.integrators import SimulationError

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
IDEAL = dict(fluid=FLUID, positions=np.zeros((2, 3)), orientations=[[1.0, 0, 0], [0, 1.0, 0]], realizations=11,
             kT=1.0, dt=1e-3, seed=3, v0=1.0, fields=F.HarmonicTraps(1.0), plane=(0, 0, 1), n_steps=250,
             sample_every=100)  # samples at 100, 200 and the end 250
HYDRO = dict(fluid=FLUID, positions=np.array([[0.0, 0, 0], [3.0, 0.5, 0]]), orientations=[[0, 0, 1.0], [0, 1.0, 0]],
             realizations=3, kT=1.0, dt=1e-2, seed=5, v0=1.0, slip={"V2s": 0.5}, n_steps=5, sample_every=2)


@pytest.fixture(scope="module")
def client():
    """One local cluster of 2 worker processes (1 thread, 1 numba thread each) for the module."""
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                                  env={"NUMBA_NUM_THREADS": "1"}) as cluster, distributed.Client(cluster) as c:
        yield c


def assert_same(a, b):
    """Bit-identical ensemble results: samples, sample times and final state."""
    assert np.array_equal(a.times, b.times)
    assert np.array_equal(a.positions, b.positions)
    assert np.array_equal(a.orientations, b.orientations)
    assert np.array_equal(a.state.positions, b.state.positions)
    assert np.array_equal(a.state.orientations, b.state.orientations)
    assert a.state.step == b.state.step


def test_chunk_bounds():
    assert chunk_bounds(11, 3) == [(0, 4), (4, 8), (8, 11)]
    assert chunk_bounds(5, [1, 4]) == [(0, 1), (1, 5)]
    assert chunk_checkpoint_path("/d/run.h5", 4, 8).name == "run.r4-8.h5"
    for bad in (0, 12, [5, 5], [0, 11], "3", 2.0):
        with pytest.raises(ValueError, match="chunks"):
            chunk_bounds(11, bad)


def test_first_realization_reruns_a_subset_alone():
    """The offset the chunks use: realizations 4..6 run alone equal rows 4..6 of the whole run."""
    full = run_ideal_ensemble(**IDEAL)
    part = run_ideal_ensemble(**{**IDEAL, "realizations": 3, "first_realization": 4})
    assert np.array_equal(part.positions, full.positions[:, 4:7])
    hfull = run_hydro_ensemble(**HYDRO)
    hpart = run_hydro_ensemble(**{**HYDRO, "realizations": 2, "first_realization": 1})
    assert np.array_equal(hpart.positions, hfull.positions[:, 1:])
    with pytest.raises(ValueError, match="first"):
        run_ideal_ensemble(**{**IDEAL, "first_realization": -1})


def test_ideal_distributed_equals_serial_for_any_chunking(client):
    serial = run_ideal_ensemble(**IDEAL)
    assert serial.positions.shape == (3, 11, 2, 3)
    # the realizations differ from each other, so equal results mean each drew its own stream
    assert len({serial.positions[-1, m, 0, 0] for m in range(11)}) == 11
    for chunks in (None, 1, 3, [1, 1, 9], 11):  # 11 realizations: not divisible by 2 or 3
        dist = run_ensemble_distributed("ideal", scheduler=client, chunks=chunks, **IDEAL)
        assert_same(dist, serial)
        assert np.array_equal(dist.state.rng, serial.state.rng)  # the streams continue identically


def test_local_cluster_default_and_per_realization_start(tmp_path):
    """scheduler=None starts (and closes) its own cluster; per-realization starts (M, N, 3) are sliced."""
    rng = np.random.default_rng(1)
    pos = rng.normal(size=(7, 2, 3)) * [1, 1, 0]
    kw = {**IDEAL, "positions": pos, "realizations": 7}
    serial = run_ideal_ensemble(**kw)
    dist = run_ensemble_distributed("ideal", n_workers=2, chunks=3, **kw)
    assert_same(dist, serial)


def test_hydro_distributed_equals_serial(client):
    serial = run_hydro_ensemble(**HYDRO)
    assert serial.positions.shape == (3, 3, 2, 3)
    for chunks in ([1, 2], 3):
        dist = run_ensemble_distributed("hydro", scheduler=client, chunks=chunks, progress=True, **HYDRO)
        assert_same(dist, serial)
        assert [g.bit_generator.state for g in dist.state.rng] == [g.bit_generator.state for g in serial.state.rng]


def test_scheduler_address_and_checkpoints_interoperate_with_serial(client, tmp_path):
    """Connect by address. Stopped at 170 steps and resumed to 300, a distributed run equals the serial
    run stopped and resumed the same way (samples at 100, 170, 200, 300) and ends in the state of an
    uninterrupted run; its merged file equals the serial checkpoint (parameters included); a serial run
    continues the merged file and a distributed run a serial file (split into chunk files) alike."""
    address = client.scheduler.address
    kw = {**IDEAL, "checkpoint_every": 50}
    sck, dck = tmp_path / "serial.h5", tmp_path / "run.h5"
    s170 = run_ideal_ensemble(**{**kw, "n_steps": 170, "checkpoint": sck})
    d170 = run_ensemble_distributed("ideal", scheduler=address, chunks=3, **{**kw, "n_steps": 170, "checkpoint": dck})
    assert_same(d170, s170)
    for a, b in chunk_bounds(11, 3):
        state, params, *_ = read_checkpoint(chunk_checkpoint_path(dck, a, b))
        assert state.step == 170 and params["realizations"] == b - a and params.get("first_realization", 0) == a
    s300 = run_ideal_ensemble(**{**kw, "n_steps": 300, "checkpoint": sck})
    d300 = run_ensemble_distributed("ideal", scheduler=address, chunks=3, **{**kw, "n_steps": 300, "checkpoint": dck})
    assert_same(d300, s300)
    assert np.allclose(d300.times, [0.1, 0.17, 0.2, 0.3], rtol=1e-15, atol=0)
    uninterrupted = run_ideal_ensemble(**{**kw, "n_steps": 300})
    assert np.array_equal(d300.state.positions, uninterrupted.state.positions)
    s_state, s_params, s_times, s_pos, _ = read_checkpoint(sck)
    d_state, d_params, d_times, d_pos, _ = read_checkpoint(dck)
    assert d_params == s_params and d_times == s_times and np.array_equal(d_pos, s_pos)
    assert np.array_equal(d_state.rng, s_state.rng) and d_state.step == s_state.step == 300
    serial_from_merged = run_ideal_ensemble(**{**kw, "n_steps": 400, "checkpoint": dck})
    dist_from_serial = run_ensemble_distributed("ideal", scheduler=client, chunks=2,
                                                **{**kw, "n_steps": 400, "checkpoint": sck})
    assert_same(dist_from_serial, serial_from_merged)
    uninterrupted = run_ideal_ensemble(**{**kw, "n_steps": 400})
    assert np.array_equal(dist_from_serial.state.positions, uninterrupted.state.positions)
    assert chunk_checkpoint_path(sck, 6, 11).exists()
    with pytest.raises(ValueError, match=r"different parameters \['dt'\]"):  # refused on the client
        run_ensemble_distributed("ideal", scheduler=client, **{**kw, "n_steps": 500, "checkpoint": dck, "dt": 2e-3})


def test_seed_none_draws_one_seed_for_all_chunks(client, tmp_path):
    ck = tmp_path / "none.h5"
    dist = run_ensemble_distributed("ideal", scheduler=client, chunks=3, **{**IDEAL, "seed": None, "checkpoint": ck})
    seed = read_checkpoint(ck)[1]["seed"]
    assert isinstance(seed, int)
    assert_same(dist, run_ideal_ensemble(**{**IDEAL, "seed": seed}))
    again = run_ensemble_distributed("ideal", scheduler=client, chunks=3,
                                     **{**IDEAL, "seed": None, "n_steps": 300, "checkpoint": ck})
    want = run_ideal_ensemble(**{**IDEAL, "seed": seed, "n_steps": 300})  # resumed with the recorded seed:
    assert np.array_equal(again.state.positions, want.state.positions)  # (samples also hold the end at 250)
    assert np.array_equal(again.positions[[0, 1, 3]], want.positions)


def test_failure_in_a_chunk_raises_simulation_error(client):
    """Realizations 4.. start far out in the trap (a step of mu_T k x dt = 13 > max_jump = radius):
    the first failing chunk is named, with its state."""
    pos = np.zeros((11, 2, 3))
    pos[4:, :, 0] = 1e4
    with pytest.raises(SimulationError, match=r"chunk of realizations 4 \.\. 7 .*max_jump") as err:
        run_ensemble_distributed("ideal", scheduler=client, chunks=[4, 4, 3], **{**IDEAL, "positions": pos})
    assert err.value.state.positions.shape == (4, 2, 3)


def test_sweep_keeps_input_order(client):
    grid = [{"a": a, "b": b} for a in range(4) for b in (1.0, 2.0)]
    assert sweep(lambda a, b: a * 10 + b, grid, scheduler=client) == [a * 10 + b for a in range(4) for b in (1.0, 2.0)]
    assert sweep(lambda a, b: (a, b), {"a": [1, 2], "b": [0, 1]}, scheduler=client) == [(1, 0), (1, 1), (2, 0), (2, 1)]
    assert product_grid(a=[1, 2], b=[3]) == [{"a": 1, "b": 3}, {"a": 2, "b": 3}]
    with pytest.raises(ZeroDivisionError):
        sweep(lambda a: 1 / a, [{"a": 1}, {"a": 0}], scheduler=client)
    with pytest.raises(ValueError, match="parameter_grid"):
        sweep(lambda a: a, [{"a": 1}, 2], scheduler=client)
    with pytest.raises(ValueError, match="function"):
        sweep(3, [{"a": 1}], scheduler=client)


def test_bad_input():
    with pytest.raises(ValueError, match=r"kind must be one of \['hydro', 'ideal'\]"):
        run_ensemble_distributed("abp", **IDEAL)
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="n_workers must be an int >= 1"):
            run_ensemble_distributed("ideal", n_workers=bad, **IDEAL)
        with pytest.raises(ValueError, match="n_workers must be an int >= 1"):
            sweep(abs, [{"x": 1}], n_workers=bad)
    with pytest.raises(ValueError, match=r"unknown arguments \['noise'\]"):
        run_ensemble_distributed("ideal", noise="lanczos", **IDEAL)
    with pytest.raises(ValueError, match=r"missing arguments \['dt'\]"):
        run_ensemble_distributed("ideal", **{k: v for k, v in IDEAL.items() if k != "dt"})
    with pytest.raises(ValueError, match="dt must be a positive"):  # checked on the client, no cluster started
        run_ensemble_distributed("ideal", **{**IDEAL, "dt": -1.0})
    with pytest.raises(ValueError, match="realizations = 5 but"):
        run_ensemble_distributed("ideal", **{**IDEAL, "positions": np.zeros((11, 2, 3)), "realizations": 5})
    with pytest.raises(ValueError, match="scheduler: could not connect to 'tcp://127.0.0.1:9' within 1 s"):
        run_ensemble_distributed("ideal", scheduler="tcp://127.0.0.1:9", timeout=1, **IDEAL)
    with pytest.raises(ValueError, match="scheduler: could not connect"):
        sweep(abs, [{"x": 1}], scheduler="nonsense://host", timeout=1)
    with pytest.raises(ValueError, match="scheduler must be None"):
        run_ensemble_distributed("ideal", scheduler=8786, **IDEAL)
    with pytest.raises(ValueError, match="timeout"):
        run_ensemble_distributed("ideal", timeout=0, **IDEAL)
