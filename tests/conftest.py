import os

# one BLAS thread per test process: the dense eigenvalue problems of the stability are small
# and many, and a shared machine oversubscribed by threaded BLAS runs them 30 times slower
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import matplotlib  # noqa: E402  (after the BLAS thread setting)
import numpy as np  # noqa: E402
import pytest  # noqa: E402

matplotlib.use("Agg")


@pytest.fixture(autouse=True)
def _strict_floats():
    """A NaN or an overflow fails loudly."""
    old = np.seterr(all="raise", under="ignore")
    yield
    np.seterr(**old)
