"""Subcommands of the ``safety-filter`` CLI, one module each (see :mod:`safety_filter.cli`)."""
