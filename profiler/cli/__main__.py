"""`python -m profiler.cli`: the `profiler` command."""
import sys

from profiler.cli import main

sys.exit(main())
