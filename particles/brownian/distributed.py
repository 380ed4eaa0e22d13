"""Ensembles and parameter sweeps on a Dask cluster (a local cluster by default).

:func:`run_ensemble_distributed` splits the M realizations of :func:`.run_ideal_ensemble` or
:func:`.run_hydro_ensemble` into chunks of consecutive realizations ``[first, first + k)`` and runs
each chunk on a worker with ``first_realization=first``. A realization's random stream depends only
on ``(seed, its index)`` (ideal path: xoshiro256** seeded by splitmix64 of the root and the index,
:mod:`.rng`; hydrodynamic path: child ``index`` of ``SeedSequence(seed)``), and realizations do not
interact, so the gathered result is bit-identical to the serial run with the same seed, whatever the
number of workers or chunks (on workers with the same CPU and library versions: the compiled kernels
may use FMA contraction, chosen per CPU).

Checkpoints are per chunk: with ``checkpoint="run.h5"`` chunk ``[a, b)`` writes ``run.r<a>-<b>.h5``
(atomic writes, as in :mod:`.ensemble`) on a file system that the workers and the client share, and
resumes from it; at the end the chunks are merged into ``run.h5``, the file the serial run writes
(same arrays and parameters), so a serial run resumes from it, and a distributed run resumes from a
serial checkpoint by splitting it into the chunk files it lacks. Files already written are never
overwritten by older data.

:func:`sweep` maps a picklable function over a list (or grid) of parameter dicts.
"""

from __future__ import annotations

import contextlib
import inspect
import itertools
import os
import pathlib
import sys
from collections.abc import Mapping, Sequence

import numpy as np

from .ensemble import EnsembleResult, read_checkpoint, run_hydro_ensemble, run_ideal_ensemble, write_checkpoint
from .integrators import EnsembleState, SimulationError

__all__ = ["run_ensemble_distributed", "sweep", "product_grid", "chunk_bounds", "chunk_checkpoint_path"]

_RUNNERS = {"ideal": run_ideal_ensemble, "hydro": run_hydro_ensemble}


# ---------------------------------------------------------------------------------------------- clusters


def _check_n_workers(n_workers) -> int:
    if isinstance(n_workers, (bool, np.bool_)) or not isinstance(n_workers, (int, np.integer)) or n_workers < 1:
        raise ValueError(f"n_workers must be an int >= 1, got {n_workers!r}")
    return int(n_workers)


@contextlib.contextmanager
def _client(scheduler, n_workers: int, timeout: float):
    """A ``distributed.Client``: a new LocalCluster (scheduler=None, closed on exit), a connection to the
    scheduler at an address (closed on exit), or the given Client / cluster object."""
    from distributed import Client, LocalCluster

    if isinstance(scheduler, Client):
        yield scheduler
        return
    if scheduler is None:
        threads = str(max(1, (os.cpu_count() or 1) // n_workers))  # numba threads per worker process
        with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                          env={"NUMBA_NUM_THREADS": threads}) as cluster, Client(cluster) as client:
            yield client
        return
    if isinstance(scheduler, str) or hasattr(scheduler, "scheduler_address"):
        what = scheduler if isinstance(scheduler, str) else scheduler.scheduler_address
        try:
            client = Client(scheduler, timeout=timeout)
        except (OSError, ValueError, TypeError) as err:
            raise ValueError(f"scheduler: could not connect to {what!r} within {timeout:g} s ({err}); give an "
                             "address 'tcp://host:port' of a running dask scheduler, a distributed.Client, or "
                             "None for a local cluster") from err
        with client:
            yield client
        return
    raise ValueError(f"scheduler must be None (a local cluster), an address 'tcp://host:port', a "
                     f"distributed.Client or a dask cluster, got {type(scheduler).__name__}")


def _check_timeout(timeout) -> float:
    try:
        t = float(timeout)
    except (TypeError, ValueError):
        t = float("nan")
    if not (t > 0 and np.isfinite(t)):
        raise ValueError(f"timeout must be a positive number of seconds, got {timeout!r}")
    return t


def _n_cluster_workers(client) -> int:
    return max(1, len(client.scheduler_info().get("workers", {})))


def _gather(client, futures, progress: bool, label: str) -> list:
    """Results of the futures in their order; with ``progress`` a bar (tqdm, else lines on stderr)."""
    if progress:
        from distributed import as_completed

        try:
            from tqdm import tqdm

            bar = tqdm(total=len(futures), desc=label, unit="chunk")
        except ImportError:
            bar = None
        for done, _ in enumerate(as_completed(futures), 1):
            if bar is not None:
                bar.update(1)
            else:
                print(f"{label}: {done}/{len(futures)}", file=sys.stderr, flush=True)
        if bar is not None:
            bar.close()
    return client.gather(futures)


# ---------------------------------------------------------------------------------------------- chunks


def chunk_bounds(realizations: int, chunks) -> list[tuple[int, int]]:
    """Consecutive ``(first, stop)`` realization ranges covering ``0 .. realizations - 1``.

    Args:
        realizations: M >= 1.
        chunks: the number of chunks (1 <= chunks <= M; sizes differ by at most one, larger first),
            or a sequence of chunk sizes (each >= 1) that sum to M.
    """
    m = int(realizations)
    if isinstance(chunks, (int, np.integer)) and not isinstance(chunks, (bool, np.bool_)):
        c = int(chunks)
        if not 1 <= c <= m:
            raise ValueError(f"chunks must be an int in [1, realizations = {m}] or a list of chunk sizes, got {c}")
        q, r = divmod(m, c)
        sizes = [q + 1] * r + [q] * (c - r)
    elif isinstance(chunks, Sequence) and not isinstance(chunks, str) and len(chunks) > 0:
        sizes = list(chunks)
        if not all(isinstance(s, (int, np.integer)) and not isinstance(s, bool) and s >= 1 for s in sizes) \
                or sum(sizes) != m:
            raise ValueError(f"chunks as a list must hold ints >= 1 that sum to realizations = {m}, got {chunks!r}")
    else:
        raise ValueError(f"chunks must be an int in [1, realizations = {m}] or a list of chunk sizes, got {chunks!r}")
    edges = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    return [(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]


def chunk_checkpoint_path(checkpoint, first: int, stop: int) -> pathlib.Path:
    """``run.h5 -> run.r<first>-<stop>.h5``: the checkpoint of realizations ``first .. stop - 1``."""
    p = pathlib.Path(checkpoint)
    return p.with_name(f"{p.stem}.r{first}-{stop}{p.suffix}")


def _chunk_kwargs(kwargs: dict, m: int, first: int, stop: int, base: int) -> dict:
    """Arguments of the serial run for realizations ``first .. stop - 1`` (per-realization arrays sliced)."""
    out = dict(kwargs, realizations=stop - first, first_realization=base + first)
    for name in ("positions", "orientations"):
        a = np.asarray(kwargs[name], dtype=float)
        if a.ndim == 3:
            if a.shape[0] != m:
                raise ValueError(f"{name} has {a.shape[0]} realizations, expected realizations = {m}")
            out[name] = a[first:stop]
    return out


def _slice_state(state, first: int, stop: int):
    rng = state.rng[first:stop].copy() if isinstance(state.rng, np.ndarray) else list(state.rng[first:stop])
    return EnsembleState(state.positions[first:stop].copy(), state.orientations[first:stop].copy(), rng, state.step,
                         state.dt)


def _merge_states(states):
    s0 = states[0]
    pos = np.concatenate([s.positions for s in states])
    ori = np.concatenate([s.orientations for s in states])
    if isinstance(s0.rng, np.ndarray):
        return EnsembleState(pos, ori, np.concatenate([s.rng for s in states]), s0.step, s0.dt)
    return EnsembleState(pos, ori, [g for s in states for g in s.rng], s0.step, s0.dt)


def _checkpoint_step(path) -> int:
    import h5py

    with h5py.File(path, "r") as f:
        return int(f.attrs["step"])


def _run_chunk(kind: str, kwargs: dict):
    """Worker task: the serial run of one chunk; a SimulationError comes back as a value (message, state,
    step, realization within the chunk, particle, reason) and is raised again on the client."""
    try:
        return "ok", _RUNNERS[kind](**kwargs)
    except SimulationError as err:
        return "failed", (str(err), err.state, err.step, err.realization, err.particle, err.reason)


# ---------------------------------------------------------------------------------------------- ensembles


def run_ensemble_distributed(kind: str, *, scheduler=None, n_workers: int = 2, chunks=None, progress: bool = False,
                             timeout: float = 30.0, **kwargs) -> EnsembleResult:
    """Run :func:`.run_ideal_ensemble` (``kind="ideal"``) or :func:`.run_hydro_ensemble` (``"hydro"``)
    with its realizations split into chunks that run on Dask workers.

    The result (final state, sample times (S,), samples (S, M, N, 3)) equals the serial run with the
    same arguments bit for bit, whatever ``n_workers`` and ``chunks``.

    Args:
        kind: ``"ideal"`` or ``"hydro"``.
        scheduler: None (start a ``LocalCluster(n_workers, threads_per_worker=1, processes=True)`` and
            close it at the end), the address of a running scheduler (``"tcp://host:port"``), a
            ``distributed.Client`` (left open) or a dask cluster object.
        n_workers: worker processes of the local cluster (>= 1).
        chunks: number of chunks (default: one per worker) or a list of chunk sizes summing to M.
        progress: show a progress bar over the chunks.
        timeout: seconds to wait for a connection to ``scheduler`` [s].
        **kwargs: the arguments of the serial function (``fluid``, ``positions``, ``orientations``,
            ``realizations``, ``n_steps``, ``kT``, ``dt``, ``seed``, ...). ``seed=None`` draws one seed
            for all chunks (read back from an existing checkpoint when resuming). ``checkpoint``: a path;
            chunks write ``chunk_checkpoint_path(checkpoint, first, stop)`` and the merged run ``checkpoint``.

    Raises:
        ValueError: unknown ``kind``, bad ``n_workers``/``chunks``/``scheduler``, unknown or bad run
            arguments (checked on the client before anything is sent), checkpoints of other parameters.
        SimulationError: a chunk stopped (NaN, step too large); ``state`` holds that chunk's state,
            ``realization`` the failing realization's index in the whole run (counted from ``first_realization``).
    """
    if kind not in _RUNNERS:
        raise ValueError(f"kind must be one of {sorted(_RUNNERS)}, got {kind!r}")
    n_workers = _check_n_workers(n_workers)
    timeout = _check_timeout(timeout)
    runner = _RUNNERS[kind]
    names = [p for p in inspect.signature(runner).parameters]
    unknown = sorted(set(kwargs) - set(names))
    if unknown:
        raise ValueError(f"unknown arguments {unknown} for kind={kind!r}; allowed: {names}")
    missing = [p.name for p in inspect.signature(runner).parameters.values()
               if p.default is inspect.Parameter.empty and p.name not in kwargs]
    if missing:
        raise ValueError(f"missing arguments {missing} for kind={kind!r}")
    kwargs = dict(kwargs)
    base = kwargs.pop("first_realization", 0)
    checkpoint = kwargs.get("checkpoint")
    resume = kwargs.get("resume", True)
    merged = None if checkpoint is None else pathlib.Path(checkpoint)
    if kwargs.get("seed", 0) is None:
        kwargs["seed"] = _recorded_seed(merged, resume)

    # validate every argument here (the serial function with no steps); this also reads and checks the
    # parameters of an existing checkpoint of the whole run
    probe = runner(**dict(kwargs, n_steps=0, first_realization=base,
                          checkpoint=merged if (merged is not None and resume and merged.exists()) else None))
    m = probe.state.positions.shape[0]
    if int(kwargs["realizations"]) != m:
        raise ValueError(f"realizations = {kwargs['realizations']} but positions/orientations hold {m} realizations")

    with _client(scheduler, n_workers, timeout) as client:
        bounds = chunk_bounds(m, min(m, n_workers if scheduler is None else _n_cluster_workers(client))
                              if chunks is None else chunks)
        tasks = [_chunk_kwargs(kwargs, m, a, b, base) for a, b in bounds]
        if merged is not None:
            for t, (a, b) in zip(tasks, bounds):
                t["checkpoint"] = chunk_checkpoint_path(merged, a, b)
            if resume and merged.exists():
                _split_checkpoint(merged, probe, bounds, [t["checkpoint"] for t in tasks])
        futures = [client.submit(_run_chunk, kind, t, pure=False) for t in tasks]
        results = _gather(client, futures, progress, f"{kind} ensemble")

    for (status, value), (a, b) in zip(results, bounds):
        if status == "failed":
            message, state, step, realization, particle, reason = value
            raise SimulationError(f"chunk of realizations {base + a} .. {base + b - 1} (realization indices below "
                                  f"count from {base + a}): {message}", state, step=step,
                                  realization=None if realization is None else a + realization, particle=particle,
                                  reason=reason)
    parts = [value for _, value in results]
    if len({p.state.step for p in parts}) > 1:
        raise RuntimeError(f"chunks ended at different steps {[p.state.step for p in parts]}: some chunk checkpoints "
                           "are ahead of the requested n_steps; run with n_steps >= the largest")
    times = parts[0].times
    for p in parts[1:]:
        if not np.array_equal(p.times, times):
            raise RuntimeError("chunks returned different sample times; were their checkpoints written by "
                               "runs with different sample_every?")
    result = EnsembleResult(_merge_states([p.state for p in parts]), times,
                            np.concatenate([p.positions for p in parts], axis=1),
                            np.concatenate([p.orientations for p in parts], axis=1))
    if merged is not None and tasks[0]["checkpoint"].exists():  # (no file when no step was taken)
        _, params, *_ = read_checkpoint(tasks[0]["checkpoint"])
        params = dict(params, realizations=m)
        params.pop("first_realization", None)
        if base:
            params["first_realization"] = int(base)
        # resume=False starts afresh (as the serial run does); otherwise never replace a later state
        if not resume or not merged.exists() or _checkpoint_step(merged) <= result.state.step:
            write_checkpoint(merged, result.state, params, list(result.times), list(result.positions),
                             list(result.orientations))
    return result


def _recorded_seed(merged, resume):
    """seed=None: the seed of an existing checkpoint of this run, else a fresh one (128-bit entropy)."""
    if merged is not None and resume:
        candidates = [merged] + sorted(merged.parent.glob(f"{merged.stem}.r*-*{merged.suffix}"))
        for path in candidates:
            if path.exists():
                _, params, *_ = read_checkpoint(path)
                if params.get("seed") is not None:
                    return int(params["seed"])
    return int(np.random.SeedSequence().entropy)


def _split_checkpoint(merged, probe, bounds, paths) -> None:
    """Write the chunk files that do not exist yet from the checkpoint of the whole run (``probe`` is the
    state read from it). Existing chunk files are left alone (they may hold other data)."""
    _, params, times, spos, sori = read_checkpoint(merged)
    spos, sori = np.asarray(spos), np.asarray(sori)
    base = int(params.get("first_realization", 0))
    for (a, b), path in zip(bounds, paths):
        if path.exists():
            continue
        chunk_params = dict(params, realizations=b - a)
        chunk_params.pop("first_realization", None)
        if base + a:
            chunk_params["first_realization"] = base + a
        write_checkpoint(path, _slice_state(probe.state, a, b), chunk_params, times, list(spos[:, a:b]),
                         list(sori[:, a:b]))


# ---------------------------------------------------------------------------------------------- sweeps


def product_grid(**axes) -> list[dict]:
    """The Cartesian product of parameter lists as a list of dicts (last axis fastest):
    ``product_grid(a=[1, 2], b=[0, 1]) -> [{a: 1, b: 0}, {a: 1, b: 1}, {a: 2, b: 0}, {a: 2, b: 1}]``."""
    for k, v in axes.items():
        if isinstance(v, (str, bytes)) or not isinstance(v, (Sequence, np.ndarray)) or len(v) == 0:
            raise ValueError(f"product_grid: axis {k!r} must be a non-empty list of values, got {v!r}")
    keys = list(axes)
    return [dict(zip(keys, values)) for values in itertools.product(*(axes[k] for k in keys))]


def _call(function, params):
    return function(**params)


def sweep(function, parameter_grid, *, scheduler=None, n_workers: int = 2, progress: bool = False,
          timeout: float = 30.0) -> list:
    """``[function(**p) for p in parameter_grid]`` evaluated on a Dask cluster, results in input order.

    Args:
        function: a picklable callable (module-level function, or a lambda/closure: cloudpickle).
        parameter_grid: a list of dicts of keyword arguments, or a dict of lists (expanded by
            :func:`product_grid`, last key fastest).
        scheduler, n_workers, timeout: as in :func:`run_ensemble_distributed`.

    The first exception raised by a call is raised here (with the worker's traceback).
    """
    if not callable(function):
        raise ValueError(f"function must be callable, got {type(function).__name__}")
    n_workers = _check_n_workers(n_workers)
    timeout = _check_timeout(timeout)
    if isinstance(parameter_grid, Mapping):
        grid = product_grid(**parameter_grid)
    elif isinstance(parameter_grid, Sequence) and not isinstance(parameter_grid, str):
        grid = list(parameter_grid)
        bad = [i for i, p in enumerate(grid) if not isinstance(p, Mapping)]
        if bad:
            raise ValueError(f"parameter_grid must be a list of dicts of keyword arguments; entry {bad[0]} is "
                             f"{type(grid[bad[0]]).__name__}")
    else:
        raise ValueError(f"parameter_grid must be a list of dicts or a dict of lists, got "
                         f"{type(parameter_grid).__name__}")
    if not grid:
        return []
    with _client(scheduler, n_workers, timeout) as client:
        futures = [client.submit(_call, function, dict(p), pure=False) for p in grid]
        return _gather(client, futures, progress, "sweep")
