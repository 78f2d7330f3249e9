"""numpydoc sections on every public name (issue 34), in the way python-control's
``docstrings_test.py`` checks its own: a summary, every parameter of the signature in
``Parameters`` (a dataclass's fields in ``Attributes``), and ``Returns`` on every function."""

import dataclasses
import importlib
import inspect

import pytest

numpydoc = pytest.importorskip("numpydoc.docscrape")

MODULES = ["h2hinf", "lmi", "nonsmooth", "h2hinf.models", "h2hinf.kernels",
           "h2hinf.models.etlf_design"]


def _public(mod):
    m = importlib.import_module(mod)
    for n in m.__all__:
        o = getattr(m, n)
        if inspect.isfunction(o) or (inspect.isclass(o) and not issubclass(o, (Exception, Warning))):
            yield f"{mod}.{n}", o


def _parameters(o):
    """The parameters a docstring must document: the signature's (the constructor's for a
    class; none for a dict-based result), ``self`` and ``*args`` left out."""
    f = o.__init__ if inspect.isclass(o) else o
    if inspect.isclass(o) and ("__init__" not in vars(o) and not dataclasses.is_dataclass(o)):
        return []
    sig = inspect.signature(f)
    return [p for p, v in sig.parameters.items()
            if p != "self" and v.kind is not inspect.Parameter.VAR_POSITIONAL]


def _documented(doc, *sections):
    names = set()
    for s in sections:
        for p in doc[s]:
            names |= {n.strip().lstrip("*") for n in p.name.split(",")}
    return names


@pytest.mark.parametrize("name,obj", [x for m in MODULES for x in _public(m)],
                         ids=lambda v: v if isinstance(v, str) else "")
def test_numpydoc_sections_are_complete(name, obj):
    from numpydoc.docscrape import ClassDoc, FunctionDoc
    assert inspect.getdoc(obj), f"{name}: no docstring"
    if inspect.isclass(obj):
        doc = ClassDoc(obj, config={"show_class_members": False})
        sections = ("Parameters", "Attributes") if dataclasses.is_dataclass(obj) else ("Parameters",)
    else:
        doc = FunctionDoc(obj)
        sections = ("Parameters",)
        assert doc["Returns"] or doc["Yields"], f"{name}: no Returns section"
    assert doc["Summary"], f"{name}: no summary line"
    missing = [p for p in _parameters(obj) if p not in _documented(doc, *sections)]
    assert not missing, f"{name}: parameters not documented: {missing}"
