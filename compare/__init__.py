"""Conservatism measures and comparison studies (``python -m compare --help``)."""

from ._io import output_dir

__all__ = ["output_dir"]
