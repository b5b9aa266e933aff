"""Results as self-describing xarray Datasets, and netCDF files written atomically.

Every variable carries ``units`` (from :data:`vesicle.model.units.UNITS`) and ``long_name``; the
global attributes say how the file was made (package version, git commit, method, N,
tolerances, the problem).  :func:`write_netcdf` writes under a temporary name in the same
folder and renames, so an interrupted run never leaves a half-written file.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import xarray as xr

from vesicle.errors import RunError
from vesicle.model.units import UNITS
from vesicle.model.variables import attrs as variable_attrs

_GIT_COMMIT: str | None = None

#: status of a point in a sweep; stored as the integer index, with flag_values/flag_meanings;
#: ``unresolved``: converged on a grid that does not resolve the shape (its independent
#: force estimates disagree, :func:`vesicle.filaments.rod.resolution`)
STATUS_FLAGS = (
    "converged",
    "not_converged",
    "infeasible",
    "failed",
    "diverged",
    "branch_lost",
    "unresolved",
)


def package_version() -> str:
    """The installed vesicle's version (the ``version`` of pyproject.toml)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("vesicle")
    except PackageNotFoundError:
        return "unknown"


def status_code(status: str) -> int:
    """Integer code of a status name (see :data:`STATUS_FLAGS`)."""
    return STATUS_FLAGS.index(status)


def status_attrs() -> dict:
    """CF flag attributes for a status variable."""
    return {
        "flag_values": np.arange(len(STATUS_FLAGS), dtype=np.int8),
        "flag_meanings": " ".join(STATUS_FLAGS),
        **variable_attrs("status"),
    }


def git_commit() -> str:
    """The commit of the source tree this package runs from, or 'unknown'."""
    global _GIT_COMMIT
    if _GIT_COMMIT is None:
        here = Path(__file__).resolve().parent
        try:
            out = subprocess.run(
                ["git", "rev-parse", "HEAD"],
                cwd=here,
                capture_output=True,
                text=True,
                timeout=5,
                check=True,
            )
            commit = out.stdout.strip()
            dirty = subprocess.run(
                ["git", "status", "--porcelain", "--untracked-files=no"],
                cwd=here,
                capture_output=True,
                text=True,
                timeout=5,
                check=True,
            ).stdout.strip()
            _GIT_COMMIT = commit + ("-dirty" if dirty else "")
        except (OSError, subprocess.SubprocessError):
            _GIT_COMMIT = os.environ.get("VESICLE_GIT_COMMIT", "unknown")
    return _GIT_COMMIT


def provenance(**extra) -> dict:
    """Global attributes common to every file: package version, commit, and ``extra``
    (values that are not str/int/float are stored as JSON strings)."""
    attrs = {
        "title": "vesicle: axisymmetric vesicle shapes (Shibuya, Saito and Hyuga 2000)",
        "vesicle_version": package_version(),
        "git_commit": git_commit(),
        "units_note": (
            "lengths in R0 (A = 4 pi R0^2), energy in 8 pi kappa, pressure P R0^3/kappa, "
            "force F R0/(4 pi kappa), time eta R0^4/kappa"
        ),
        "Conventions": "CF-1.8 (in spirit)",
    }
    for k, v in extra.items():
        if v is None:
            continue
        attrs[k] = (
            v if isinstance(v, str | int | float | np.integer | np.floating) else json.dumps(v)
        )
    return attrs


def var(data, dims, units: str, long_name: str, **attrs) -> xr.Variable:
    """A variable with its ``units`` (a key of UNITS or a unit string) and ``long_name``."""
    return xr.Variable(
        dims, data, {"units": UNITS.get(units, units), "long_name": long_name, **attrs}
    )


def result_to_dataset(result, **extra_attrs) -> xr.Dataset:
    """The contour along s and the scalars of a :class:`vesicle.solvers.integrators.Result`."""
    geo = result.geometry
    p = result.problem
    s = geo.arclength
    ds = xr.Dataset(
        {
            "rho": var(geo.rho, "s", "length", "distance from the symmetry axis"),
            "z": var(geo.z, "s", "length", "height along the symmetry axis"),
            "C1": var(geo.c1, "s", "curvature", "azimuthal principal curvature z_s/rho (Eq. 8)"),
            "C2": var(geo.c2, "s", "curvature", "meridional principal curvature (Eq. 8)"),
            "H": var(geo.h, "s", "curvature", "mean curvature H = C1 + C2"),
            "energy": var(result.energy, (), "energy", "bending energy (Eq. 1)"),
            "area": var(geo.area, (), "area", "membrane area"),
            "volume": var(geo.volume, (), "volume", "enclosed volume"),
            "reduced_volume": var(geo.reduced_volume, (), "reduced_volume", "reduced volume v"),
            "sigma": var(result.sigma, (), "tension", "surface tension sigma R0^2/kappa"),
            "pressure": var(result.pressure, (), "pressure", "pressure p = P R0^3/kappa"),
            "pole_distance": var(geo.pole_distance, (), "length", "distance between the poles"),
            "equator_radius": var(geo.equator_radius, (), "length", "radius at mid-height"),
            "N": var(geo.n, (), "dimensionless", "number of grid intervals"),
            "converged": var(
                int(result.converged),
                (),
                "dimensionless",
                "1 if the steady-state criterion was met",
                flag_values="0 1",
                flag_meanings="no yes",
            ),
            "residual": var(
                result.residual,
                (),
                "1",
                "final max |v_n| (units eta R0^3/kappa... velocity in R0 per time unit)",
            ),
            "steps": var(result.steps, (), "dimensionless", "steps (or Newton iterations) taken"),
            "sim_time": var(result.sim_time, (), "time", "simulated (pseudo-)time"),
            "wall_time": var(result.wall_time, (), "seconds", "wall-clock time of the solve"),
        },
        coords={"s": var(s, "s", "length", "arclength from the bottom pole")},
    )
    ds["residual"].attrs["units"] = "R0 kappa/(eta R0^4)"
    ds["residual"].attrs["long_name"] = "final max |v_n|, the steady-state residual"
    for k, v in result.multipliers.items():
        if k in ("sigma", "pressure"):
            continue
        if k.endswith("_force"):
            ds[k] = var(v / (4 * np.pi), (), "force", f"{k.replace('_', ' ')} (multiplier)")
        elif k == "drift":
            ds[k] = var(v, (), "R0 kappa/(eta R0^4)", "rigid drift velocity along z (gauge)")
        elif k == "pole_imbalance":
            ds[k] = var(
                v / (4 * np.pi),
                (),
                "force",
                "half the difference of the two pole forces (multiplier pinning the centre)",
            )
    ds.attrs.update(
        provenance(
            method=result.method,
            status=result.status,
            message=result.message,
            tol=result.tol,
            mode=p.mode,
            problem={
                k: getattr(p, k) for k in ("mode", "v", "pressure", "tension", "c0", "rod", "ring")
            },
            **extra_attrs,
        )
    )
    return ds


@contextlib.contextmanager
def logged(log_path: str | os.PathLike, what: str = "job"):
    """Run the body with stdout, stderr and :mod:`logging` sent to ``log_path`` (the log of
    a workflow rule); an exception is logged with its traceback and raised again, but a
    :class:`vesicle.errors.RunError` (a cluster fault, a damaged input file), whose message
    says all, is logged as one line, printed as that line on stderr, and ends the job with
    exit status 1."""
    with (
        open(log_path, "w") as fh,
        contextlib.redirect_stdout(fh),
        contextlib.redirect_stderr(fh),
    ):
        logging.basicConfig(
            stream=fh,
            level=logging.INFO,
            format="%(asctime)s %(levelname)s %(message)s",
            force=True,
        )
        try:
            yield fh
        except RunError as exc:
            logging.error("%s failed: %s", what, exc)
            print(f"{what} failed: {exc}", file=sys.__stderr__, flush=True)
            raise SystemExit(1) from None
        except Exception:
            logging.exception("%s failed", what)
            raise


def write_netcdf(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write ``ds`` to ``path`` atomically: a temporary file in the same folder, then rename.

    A string variable read from another file carries that file's string width as its
    encoding, which would cut longer strings joined to it since (an assembly of per-v
    pieces); the width is dropped, so each string is written whole."""
    path = Path(path)
    ds = ds.copy()
    for var in ds.variables.values():
        if var.dtype.kind in "USO":
            var.encoding = {k: val for k, val in var.encoding.items() if k != "dtype"}
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    try:
        ds.to_netcdf(tmp, engine="netcdf4")
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 would survive the rename
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


#: the first bytes of an HDF5 file (a netCDF-4 file, what :func:`write_netcdf` writes)
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
#: the first bytes of a classic netCDF file (formats 1, 2 and 5)
CLASSIC_SIGNATURES = (b"CDF\x01", b"CDF\x02", b"CDF\x05")


def _hdf5_end_of_file(head: bytes) -> int | None:
    """The end-of-file address an HDF5 superblock (at offset 0) records, or None if the
    superblock's version is unknown or the header is cut short."""
    version = head[8]
    if version in (0, 1):
        size = head[13]
        at = (24 if version == 0 else 28) + 2 * size
    elif version in (2, 3):
        size = head[9]
        at = 12 + 2 * size
    else:
        return None
    if size not in (2, 4, 8) or len(head) < at + size:
        return None
    return int.from_bytes(head[at : at + size], "little")


def check_netcdf(path: str | os.PathLike) -> None:
    """Raise :class:`vesicle.errors.DamagedFileError` if ``path`` cannot be a whole netCDF
    file: empty, not starting with the HDF5 signature of a netCDF-4 file nor with the
    ``CDF`` of a classic one, or shorter than the end-of-file address its HDF5 superblock
    records (a file cut short by a full disk, a copy interrupted, a job killed while
    another program wrote it).  A file damaged inside, at its full length, passes here and
    fails in :func:`read_netcdf`."""
    from vesicle.errors import DamagedFileError

    path = Path(path)
    size = path.stat().st_size
    if size == 0:
        raise DamagedFileError(path, "empty (0 bytes), not a netCDF file")
    with open(path, "rb") as fh:
        head = fh.read(64)
    if head.startswith(CLASSIC_SIGNATURES):
        return
    if len(head) < 64 and HDF5_SIGNATURE.startswith(head[:8]):
        raise DamagedFileError(path, f"truncated: {size} bytes, shorter than an HDF5 header")
    if not head.startswith(HDF5_SIGNATURE):
        raise DamagedFileError(
            path,
            f"not a netCDF file (it starts with {head[:8]!r}, neither the HDF5 signature of "
            "a netCDF-4 file nor the 'CDF' of a classic one)",
        )
    end = _hdf5_end_of_file(head)
    if end is not None and size < end:
        raise DamagedFileError(
            path, f"truncated: {size} bytes, where its HDF5 header records {end}"
        )


def read_netcdf(
    path: str | os.PathLike, kind: str = "netCDF file", require: tuple[str, ...] = ()
) -> xr.Dataset:
    """The dataset of ``path``, loaded into memory, after :func:`check_netcdf`; a file that
    netCDF cannot read, or that lacks one of the global attributes ``require`` (what makes
    it a ``kind``), raises :class:`vesicle.errors.DamagedFileError` naming the file and
    what is wrong, never a traceback from inside the netCDF library."""
    from vesicle.errors import DamagedFileError

    check_netcdf(path)
    try:
        with xr.open_dataset(path) as ds:
            ds = ds.load()
    except Exception as exc:
        text = str(exc).strip().splitlines()
        raise DamagedFileError(
            path, f"cannot be read as netCDF ({type(exc).__name__}: {text[0] if text else ''})"
        ) from None
    missing = [name for name in require if name not in ds.attrs]
    if missing:
        raise DamagedFileError(
            path, f"not a {kind} (no global attribute {', '.join(map(repr, missing))})"
        )
    return ds


def jsonable(x):
    """``x`` with numpy scalars and arrays as Python ones and non-finite floats as None
    (the JSON the command line prints and the ``details`` of the boundary files)."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.bool_ | bool):
        return bool(x)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.floating | float):
        x = float(x)
        return x if math.isfinite(x) else None
    return x
