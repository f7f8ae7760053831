"""``python -m flightworthy``: the ``flightworthy`` command line (:mod:`pipeline.cli.main`)."""

from __future__ import annotations

import sys

from pipeline.cli.main import main

if __name__ == "__main__":
    sys.exit(main())
