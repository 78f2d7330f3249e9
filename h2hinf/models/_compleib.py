"""Loader of COMPleib plants (Leibfritz 2004) from the JSON export.

The data's licence is unclear: it is not shipped with h2hinf.  The loader
reads a path — by default ``$H2HINF_DATA/compleib.json`` or
``../shared/data/compleib.json`` relative to the working directory.
"""

import json
import os
from functools import lru_cache
from pathlib import Path

import control as ct
import numpy as np

from .._exceptions import DataFormatError, DataMissingError, UnknownNameError

__all__ = ["load_compleib", "compleib_names", "default_data_dir"]


def default_data_dir():
    """``$H2HINF_DATA`` if set, else ``../shared/data`` relative to the working directory.

    Returns
    -------
    pathlib.Path
        The folder.
    """
    return Path(os.environ.get("H2HINF_DATA", Path.cwd().parent / "shared" / "data"))


@lru_cache(maxsize=4)
def _read(path):
    try:
        d = json.loads(Path(path).read_text())
    except (ValueError, UnicodeDecodeError) as exc:
        raise DataFormatError(f"COMPleib data {path} is not valid JSON ({exc}): the file is "
                              "truncated or not the COMPleib export; replace it") from None
    if not isinstance(d, dict):
        raise DataFormatError(f"COMPleib data {path} holds a {type(d).__name__}, not an object "
                              "of plants by name")
    return d


def _path(path):
    p = Path(path) if path is not None else default_data_dir() / "compleib.json"
    if not p.exists():
        raise DataMissingError(
            f"COMPleib data not found at {p}; pass path=... or set H2HINF_DATA to the folder "
            "holding compleib.json (it is not distributed with h2hinf)")
    return str(p)


def compleib_names(path=None, max_nx=None):
    """Names of the plants in the file, optionally with ``nx <= max_nx``.

    Parameters
    ----------
    path : str or path-like, optional
        The data file or its folder (default: :func:`default_data_dir`).
    max_nx : int, optional
        Only the plants with at most this many states.

    Returns
    -------
    list of str
        The names, in the file's order.
    """
    d = _read(_path(path))
    return [k for k, v in d.items() if not k.startswith("_") and (max_nx is None or v["nx"] <= max_nx)]


def load_compleib(name, path=None):
    """One COMPleib plant as a generalized plant.

    Returns
    -------
    P : control.StateSpace
        Inputs ``[w; u]``, outputs ``[z; y]`` (``D22 = 0``), feedback ``u = K y``.
    info : dict
        ``nmeas``, ``ncon`` and the file's flags (``D12_full_column_rank``, ...).

    Parameters
    ----------
    name : str
        The plant's name (e.g. ``"AC1"``; :func:`compleib_names`).
    path : str or path-like, optional
        The data file or its folder (default: :func:`default_data_dir`).
    """
    if not isinstance(name, str):
        raise UnknownNameError(f"COMPleib plant names are strings (e.g. 'AC1'); got {name!r}")
    d = _read(_path(path))
    if name not in d or name.startswith("_"):
        raise UnknownNameError(f"no COMPleib plant {name!r}; see compleib_names()")
    c = d[name]
    try:
        nx, nw, nu, nz, ny = (int(c[k]) for k in ("nx", "nw", "nu", "nz", "ny"))

        def mat(key, r, k):
            M = np.array(c[key], dtype=float)
            return M.reshape(r, k) if M.size else np.zeros((r, k))

        A = mat("A", nx, nx)
        B = np.hstack([mat("B1", nx, nw), mat("B", nx, nu)])
        C = np.vstack([mat("C1", nz, nx), mat("C", ny, nx)])
        D = np.block([[mat("D11", nz, nw), mat("D12", nz, nu)],
                      [mat("D21", ny, nw),
                       mat("D22", ny, nu) if c.get("D22") else np.zeros((ny, nu))]])
    except (KeyError, TypeError, ValueError) as exc:
        what = f"field {exc} missing" if isinstance(exc, KeyError) else str(exc)
        raise DataFormatError(f"COMPleib plant {name!r} in {_path(path)} is incomplete or "
                              f"malformed ({what}); replace the data file") from None
    if not all(np.all(np.isfinite(M)) for M in (A, B, C, D)):
        raise DataFormatError(f"COMPleib plant {name!r} in {_path(path)} has non-finite entries")
    P = ct.ss(A, B, C, D, name=name)
    info = {k: v for k, v in c.items() if k not in ("A", "B1", "B", "C1", "C", "D11", "D12", "D21", "D22")}
    info.update(nmeas=ny, ncon=nu)
    return P, info
