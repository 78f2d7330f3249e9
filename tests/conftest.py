"""Shared fixtures: the read-only data folder beside the repository.

The data (COMPleib, ET curves, reference cases) is never copied into the
repository.  A test that needs a file *fails* when it is missing and ``CI``
is set, and is skipped otherwise.
"""

import json
import os
from pathlib import Path

import numpy as np
import pytest

DATA = Path(os.environ.get("H2HINF_DATA", Path(__file__).resolve().parents[1].parent / "shared" / "data"))


def data_file(name):
    path = DATA / name
    if not path.exists():
        msg = f"data file {path} is missing (set H2HINF_DATA to the shared/data folder)"
        if os.environ.get("CI"):
            pytest.fail(msg)
        pytest.skip(msg)
    return path


_CASES = None


def reference_case(case_id):
    """One case of ``reference_cases.json`` with float arrays A, B, C, D."""
    global _CASES
    if _CASES is None:
        _CASES = {c["id"]: c for c in json.loads(data_file("reference_cases.json").read_text())["cases"]}
    c = dict(_CASES[case_id])
    for k in "ABCD":
        c[k] = np.array(c[k], dtype=float, ndmin=2)
    n = c["A"].shape[0] if c["A"].size else 0
    if n == 0:
        c["A"] = np.zeros((0, 0))
    c["B"] = c["B"].reshape(n, -1) if c["B"].size else np.zeros((n, c["D"].shape[1]))
    c["C"] = c["C"].reshape(-1, n) if c["C"].size else np.zeros((c["D"].shape[0], n))
    return c


from oracles import ab13bd, ab13dd  # noqa: E402,F401  (the SLICOT norms, re-exported)
