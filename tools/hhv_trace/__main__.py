# `python -m hhv_trace`: the same as the `hhv-trace` console script.
# Kept separate so the CLI module stays importable without running anything.
import sys

from hhv_trace.cli import main

sys.exit(main())
