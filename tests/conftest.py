import os

# one BLAS thread: Cholesky/eigen calls inside numba-parallel loops and Dask workers would otherwise
# oversubscribe the cores (27x slower eigvals measured under contention) and differ in their last bits
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
import pytest


@pytest.fixture(autouse=True)
def _raise_on_fp_errors():
    old = np.seterr(all="raise", under="ignore")
    yield
    np.seterr(**old)


@pytest.fixture
def rng():
    return np.random.default_rng(20181025)
