"""Docstring examples are tests: every module of the library packages (issue 34)."""

import doctest
import importlib
import pkgutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ["h2hinf", "lmi", "nonsmooth"]
MODULES = sorted({p for p in PACKAGES} | {
    m.name for p in PACKAGES
    for m in pkgutil.walk_packages([str(ROOT / p)], prefix=p + ".")})
#: the calls a user starts with: each has an example that runs
MAIN_CALLS = ["lmi.synthesize", "nonsmooth.tune", "nonsmooth.design_search", "nonsmooth.PIDF",
              "h2hinf.hinfnorm", "h2hinf.h2norm", "h2hinf.Problem", "h2hinf.loop_margins"]


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name):
    res = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert res.failed == 0


def test_the_main_calls_have_examples_that_run_and_none_is_skipped():
    for name in MAIN_CALLS:
        mod, attr = name.rsplit(".", 1)
        doc = getattr(importlib.import_module(mod), attr).__doc__
        assert ">>> " in doc, f"{name} has no example"
    skipped = [str(f.relative_to(ROOT)) for p in PACKAGES for f in (ROOT / p).rglob("*.py")
               if "doctest: +SKIP" in f.read_text()]
    assert not skipped, skipped
