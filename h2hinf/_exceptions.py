"""One exception hierarchy for the whole library.

Every class derives from :class:`H2HinfError` *and* from the builtin that
describes the kind of failure, so ``except ValueError`` keeps working for
users who do not know the library (the pattern of ``control/exception.py``
and ``qpsolvers/exceptions.py``).  Messages give what was found, what was
expected, and what to try.
"""

__all__ = [
    "H2HinfError",
    "ArgumentError",
    "DimensionError",
    "NonFiniteError",
    "UnsupportedSystemError",
    "AssumptionError",
    "NotStabilizableError",
    "NotDetectableError",
    "IllPosedError",
    "GoalError",
    "SolverError",
    "BackendMissingError",
    "DataMissingError",
    "UnknownNameError",
    "NumericalWarning",
]


class H2HinfError(Exception):
    """Root of every exception raised on purpose by h2hinf."""


class ArgumentError(H2HinfError, ValueError, TypeError):
    """A scalar argument of the wrong type or outside its range (names the argument)."""


class DimensionError(H2HinfError, ValueError):
    """Arrays or signal selections whose sizes do not fit together."""


class NonFiniteError(H2HinfError, ValueError):
    """NaN or Inf in data that must be finite."""


class UnsupportedSystemError(H2HinfError, ValueError):
    """A system outside what a routine handles (discrete time, improper, ...)."""


class AssumptionError(H2HinfError, ValueError):
    """A standard synthesis assumption fails (Zhou, Doyle & Glover, Sec. 14.1)."""


class NotStabilizableError(AssumptionError):
    """(A, B2) is not stabilisable: no controller can stabilise the loop."""


class NotDetectableError(AssumptionError):
    """(A, C2) is not detectable: no controller can stabilise the loop."""


class IllPosedError(H2HinfError, ValueError):
    """The feedback interconnection is not well posed (I - D22 Dk singular)."""


class GoalError(H2HinfError, ValueError):
    """A goal that cannot be stated or met as posed (e.g. H2 with feedthrough)."""


class SolverError(H2HinfError, RuntimeError):
    """A numerical solver failed in a way that leaves no usable result."""


class BackendMissingError(H2HinfError, ImportError):
    """An optional dependency is not installed."""


class DataMissingError(H2HinfError, FileNotFoundError):
    """A data file (COMPleib, ET curves) is not where it was looked for."""


class DataFormatError(H2HinfError, ValueError):
    """A data file is there but is not what it should be (truncated, not JSON or numbers,
    a table or field missing); the message names the file and what is wrong."""


class UnknownNameError(H2HinfError, KeyError):
    """A named item (a COMPleib plant, a suspension set) that does not exist."""

    def __str__(self):          # KeyError quotes its message; say it plainly
        return str(self.args[0]) if self.args else ""


class NumericalWarning(UserWarning):
    """A result computed at reduced certainty (the message says what and by how much)."""
