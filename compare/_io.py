"""Study output: rows as JSON and CSV, and a text progress bar."""

import contextlib
import csv
import importlib
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def output_dir(path, what="--out"):
    """The output folder ``path``, created and checked writable before any computation.

    Raises :class:`h2hinf.ArgumentError` naming the folder when it is a file, cannot be
    created or is not writable (a CLI says it as argparse does, exit code 2).
    """
    from h2hinf import ArgumentError
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ArgumentError(f"{what} {str(path)!r} is a file, not a folder: give a folder "
                            "(it is created if missing)")
    try:
        path.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path, prefix=".write-test-")
        os.close(fd)
        os.unlink(tmp)
    except OSError as exc:
        raise ArgumentError(f"{what} {str(path)!r} cannot be created or written "
                            f"({exc.strerror or exc}): choose a writable folder") from None
    return path


def write_atomic(path, text):
    """Write ``text`` to ``path`` so that a reader never sees a partial file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_rows(rows, out, stem):
    """Write ``rows`` (a list of dicts) to ``out/stem.json`` and ``out/stem.csv``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_atomic(out / f"{stem}.json", json.dumps(rows, indent=2, default=float))
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(out / f"{stem}.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    return out / f"{stem}.json"


class Progress:
    """A one-line text progress bar on stderr: ``[####......] 4/10  12.3 s  eta 18 s``.

    ``update(message)`` advances by one item; ``message`` is printed above
    the bar.  With ``stream=None`` nothing is printed (tests, library use).
    """

    def __init__(self, total, label="", stream=sys.stderr, width=24):
        self.total, self.label, self.stream, self.width = max(int(total), 1), label, stream, width
        self.done, self.t0 = 0, time.perf_counter()

    def update(self, message=None):
        self.done += 1
        if self.stream is None:
            return
        el = time.perf_counter() - self.t0
        eta = el / self.done * (self.total - self.done)
        fill = int(self.width * self.done / self.total)
        bar = "#" * fill + "." * (self.width - fill)
        status = f"{self.label} [{bar}] {self.done}/{self.total}  {el:.1f} s  eta {eta:.0f} s"
        if getattr(self.stream, "isatty", lambda: False)():
            if message:
                self.stream.write("\r\033[K" + str(message) + "\n")
            self.stream.write("\r" + status + ("\n" if self.done >= self.total else ""))
        else:                                   # a log file: one line per item
            self.stream.write(status + (f"  {message}" if message else "") + "\n")
        self.stream.flush()


def oracles():
    """The tests' oracles, the studies' references (``tests/oracles.py``: SLICOT through
    slycot, dense frequency grids), from the repository's ``tests/`` folder.

    Raises
    ------
    h2hinf.BackendMissingError
        Outside the repository (``tests/`` not importable) or without slycot.
    """
    from h2hinf import BackendMissingError
    for name in ("tests.oracles", "oracles"):
        try:
            return importlib.import_module(name)
        except ModuleNotFoundError as e:
            if e.name not in (name, "tests", "slycot"):
                raise
            missing = e.name
    raise BackendMissingError(
        f"this study's references are the tests' oracles (tests/oracles.py), not found "
        f"({missing!r} missing): run it from the repository's root with the test extra "
        "installed (pip install '.[test]')")


@contextlib.contextmanager
def git_worktree(rev):
    """``(path, short_rev)`` of revision ``rev`` of this repository checked out in a temporary
    git worktree, removed afterwards (the baselines of ``versus`` and ``profiles``)."""
    root = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "baseline"
        subprocess.run(["git", "-C", str(root), "worktree", "add", "--detach", str(path), rev],
                       check=True, capture_output=True)
        try:
            short = subprocess.run(["git", "-C", str(path), "rev-parse", "--short", "HEAD"],
                                   check=True, capture_output=True, text=True).stdout.strip()
            yield path, short
        finally:
            subprocess.run(["git", "-C", str(root), "worktree", "remove", "--force", str(path)],
                           check=False, capture_output=True)
