"""``python -m safety_filter``: the ``safety-filter`` command (:mod:`safety_filter.cli`)."""

import sys

from .cli import main

sys.exit(main())
