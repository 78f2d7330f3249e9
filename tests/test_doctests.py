"""Docstring examples are tests."""

import doctest
import importlib

import pytest

MODULES = ["h2hinf._norms", "h2hinf._problem"]


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name):
    res = doctest.testmod(importlib.import_module(name))
    assert res.attempted > 0 and res.failed == 0
