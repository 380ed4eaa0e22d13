"""Benchmark: an ideal-ABP ensemble (2D trap, N = 1) serial vs on a local Dask cluster, same run, and the
check that both give bit-identical samples. Prints wall times (cluster start-up included and excluded).

On one machine the serial kernel already runs in parallel over realizations (numba threads), so a local
cluster gains nothing; the point of the Dask path is several machines (``--scheduler tcp://host:port``).

Run: python bench/bench_distributed.py [M] [n_steps] [--scheduler ADDRESS] [--workers W]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import particles
from particles import fields as F
import _record
from particles.brownian.distributed import run_ensemble_distributed
from particles.brownian.ensemble import run_ideal_ensemble


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("m", type=int, nargs="?", default=200_000)
    ap.add_argument("n_steps", type=int, nargs="?", default=1000)
    ap.add_argument("--scheduler", default=None)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    load_before = _record.load_average()
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    kw = dict(fluid=fluid, positions=np.zeros((1, 3)), orientations=[[1.0, 0, 0]], realizations=args.m, kT=1.0,
              dt=1e-3, seed=1, v0=2.0, fields=F.HarmonicTraps(1.0), plane=(0, 0, 1), n_steps=args.n_steps,
              sample_every=args.n_steps // 4)
    run_ideal_ensemble(**{**kw, "realizations": 2, "n_steps": 2})  # compile / load the cache
    t = time.perf_counter()
    serial = run_ideal_ensemble(**kw)
    t_serial = time.perf_counter() - t
    from distributed import Client, LocalCluster

    t = time.perf_counter()
    if args.scheduler is None:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                               env={"NUMBA_NUM_THREADS": str(max(1, (os.cpu_count() or 1) // args.workers))})
        client = Client(cluster)
    else:
        cluster, client = None, Client(args.scheduler, timeout=30)
    t_start = time.perf_counter() - t
    run_ensemble_distributed("ideal", scheduler=client, **{**kw, "realizations": 4, "n_steps": 2})  # warm workers
    t = time.perf_counter()
    dist = run_ensemble_distributed("ideal", scheduler=client, **kw)
    t_dist = time.perf_counter() - t
    workers = len(client.scheduler_info().get("workers", {}))
    client.close()
    if cluster is not None:
        cluster.close()
    same = np.array_equal(serial.positions, dist.positions) and np.array_equal(serial.orientations, dist.orientations)
    steps = args.m * args.n_steps
    print(f"M = {args.m}, n_steps = {args.n_steps}, workers = {workers}")
    print(f"serial      {t_serial:8.3f} s  ({steps / t_serial:.3g} particle-steps/s)")
    print(f"distributed {t_dist:8.3f} s  ({steps / t_dist:.3g} particle-steps/s; "
          f"cluster start {t_start:.2f} s not included)")
    print(f"bit-identical samples: {same}")
    _record.record(__file__, {"m": args.m, "n_steps": args.n_steps, "workers": workers, "serial_s": t_serial,
                              "distributed_s": t_dist, "cluster_start_s": t_start, "ratio": t_serial / t_dist,
                              "bit_identical": bool(same)}, load_before)


if __name__ == "__main__":
    main()
