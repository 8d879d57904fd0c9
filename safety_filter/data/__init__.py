"""Data files bundled with the library (``synthetic_crowd.csv``: see :mod:`safety_filter.sim`)."""
