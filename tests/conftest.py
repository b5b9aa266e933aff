import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")


@pytest.fixture(autouse=True)
def _strict_floats():
    """A NaN or an overflow fails loudly."""
    old = np.seterr(all="raise", under="ignore")
    yield
    np.seterr(**old)
