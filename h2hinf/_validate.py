"""Front-door checks of scalar arguments: one message style, one exception.

Each check names the argument, what it got and what it accepts, and raises
:class:`h2hinf.ArgumentError` (a ``ValueError`` and a ``TypeError``).
"""

import numbers

import numpy as np

from ._exceptions import ArgumentError

__all__ = ["check_int", "check_float", "check_choice"]


def check_int(value, name, low=None, high=None, allow_none=False, exc=ArgumentError):
    """An integer (not a bool, not 1.7) within ``[low, high]``; returns ``int``.

    ``exc``: the exception class (a dimension, say, raises ``DimensionError``).

    Parameters
    ----------
    value : object
        The value given.
    name : str
        The parameter's name in the error message.
    low, high : int, optional
        Bounds (``None``: none).
    allow_none : bool
        Accept ``None`` (returned as is).
    exc : type
        The exception class raised.

    Returns
    -------
    int or None
        The value.
    """
    if value is None and allow_none:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise exc(f"{name} must be an integer; got {value!r} ({type(value).__name__})")
    value = int(value)
    if (low is not None and value < low) or (high is not None and value > high):
        rng = f">= {low}" if high is None else f"in [{low}, {high}]"
        raise exc(f"{name} must be {rng}; got {value}")
    return value


def check_float(value, name, low=None, high=None, low_open=False, high_open=False,
                allow_none=False, allow_inf=False):
    """A real number (no NaN; inf only with ``allow_inf``) within the given bounds.

    Parameters
    ----------
    value : object
        The value given.
    name : str
        The parameter's name in the error message.
    low, high : float, optional
        Bounds (``None``: none).
    low_open, high_open : bool
        Exclude the bound itself.
    allow_none : bool
        Accept ``None`` (returned as is).
    allow_inf : bool
        Accept ``±inf``.

    Returns
    -------
    float or None
        The value as a float.

    Raises
    ------
    h2hinf.ArgumentError
        Naming the parameter, the value and what is expected.
    """
    if value is None and allow_none:
        return None
    if isinstance(value, (bool, np.bool_)) or isinstance(value, complex) or \
            not isinstance(value, (numbers.Real, np.floating, np.integer)):
        raise ArgumentError(f"{name} must be a real number; got {value!r} ({type(value).__name__})")
    value = float(value)
    if np.isnan(value) or (np.isinf(value) and not allow_inf):
        raise ArgumentError(f"{name} must be finite; got {value}")
    bad = ((low is not None and (value <= low if low_open else value < low))
           or (high is not None and (value >= high if high_open else value > high)))
    if bad:
        lo = "" if low is None else f"{'>' if low_open else '>='} {low:g}"
        hi = "" if high is None else f"{'<' if high_open else '<='} {high:g}"
        raise ArgumentError(f"{name} must be {' and '.join(s for s in (lo, hi) if s)}; got {value:g}")
    return value


def check_choice(value, name, choices):
    if value not in choices:
        raise ArgumentError(f"{name} must be one of {sorted(choices)}; got {value!r}")
    return value
