"""Conservatism measures and comparison studies (``python -m compare --help``)."""
