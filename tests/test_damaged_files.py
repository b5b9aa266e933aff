"""A damaged branch file (cut short, not netCDF at all, not a branch file) is refused where
branch files are read (vesicle.filaments.branch_file.open_branch_file) with one line naming the file
and what is wrong with it; a whole one reads back as written.  The workflow's side (the
assembling job fails, deleting the file and rerunning rebuilds only it) is in
tests/cluster/run_cluster_tests.sh."""

import numpy as np
import pytest
import xarray as xr

from vesicle.errors import DamagedFileError, RunError
from vesicle.filaments.branch_file import open_branch_file
from vesicle.model.datasets import HDF5_SIGNATURE, check_netcdf, write_netcdf


@pytest.fixture
def branch_path(tmp_path):
    ds = xr.Dataset(
        {"energy": ("point", np.linspace(0.0, 1.0, 2000))},
        attrs={"family": "rod", "v": 0.7},
    )
    return write_netcdf(ds, tmp_path / "v~0.7.nc")


def _problem(path) -> str:
    with pytest.raises(DamagedFileError) as err:
        open_branch_file(path)
    assert err.value.path == str(path) and str(path) in str(err.value)
    assert "\n" not in str(err.value) and isinstance(err.value, RunError)
    return err.value.problem


def test_a_whole_branch_file_reads_back(branch_path):
    ds = open_branch_file(branch_path)
    assert ds.attrs["family"] == "rod"
    np.testing.assert_array_equal(ds["energy"].values, np.linspace(0.0, 1.0, 2000))


@pytest.mark.parametrize("keep", [0.9, 0.5, 0.05])
def test_a_file_cut_short_is_named_truncated(branch_path, keep):
    data = branch_path.read_bytes()
    size = int(len(data) * keep)
    branch_path.write_bytes(data[:size])
    problem = _problem(branch_path)
    assert problem.startswith("truncated") and f"{size} bytes" in problem
    if size >= 64:  # the header is there: the length it records is named
        assert str(len(data)) in problem


def test_a_file_cut_inside_the_signature(branch_path):
    branch_path.write_bytes(HDF5_SIGNATURE[:5])
    assert _problem(branch_path).startswith("truncated: 5 bytes")


def test_a_file_that_is_not_netcdf(branch_path):
    branch_path.write_text("Traceback (most recent call last):\n  a log, not a dataset\n" * 5)
    problem = _problem(branch_path)
    assert problem.startswith("not a netCDF file") and "Traceba" in problem


def test_an_empty_file(branch_path):
    branch_path.write_bytes(b"")
    assert _problem(branch_path).startswith("empty (0 bytes)")


def test_a_netcdf_file_that_is_not_a_branch_file(tmp_path):
    path = write_netcdf(xr.Dataset({"x": ("i", [1.0, 2.0])}), tmp_path / "other.nc")
    check_netcdf(path)  # whole
    assert _problem(path) == "not a branch file (no global attribute 'family')"


def test_a_file_damaged_inside_is_refused_by_the_reader(branch_path):
    """Its header cut through at full length: netCDF's own error, as one line."""
    data = bytearray(branch_path.read_bytes())
    data[8:64] = b"\xff" * 56  # the superblock after the signature
    branch_path.write_bytes(bytes(data))
    problem = _problem(branch_path)
    assert problem.startswith("cannot be read as netCDF")
