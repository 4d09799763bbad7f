"""The `profiler` command (docs/commands.md): one module per command, and the composition
(compose.py), the only place that builds concrete objects: the brain, the HAL, the log.

Exit status: 0 completed; 2 bad input (FILE:LINE:COLUMN: message on stderr, nothing
started); 3 aborted (safety, SIGINT/SIGTERM) and surfaced; 4 finished without a result;
5 aborted and the surfacing never confirmed; 1 internal error, after the HAL's failsafe has
been commanded.
"""
from __future__ import annotations

import os
import signal
import sys
import traceback

# SIGINT and SIGTERM are handled from the first instant of the program, before the slow
# imports and the files: a signal then ends the process with a message (main() reports it),
# never silently (SIGTERM's default) and never with a log writer left behind. Runs install
# their own handler (common.stop_on_signals) and put this one back. A process that only
# imports this package (a sweep worker) keeps its own signal handling.
_signals_before_main: list[str] = []
_main_started = [False]


def _early_signal(signum: int, _frame: object) -> None:
    name = signal.Signals(signum).name
    if not _main_started[0]:
        _signals_before_main.append(name)
        return
    raise KeyboardInterrupt(f"stopped by {name}")


def _install_signal_handlers() -> None:
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, _early_signal)


# The console script runs as `profiler`; `python -m profiler.cli` imports this package while
# sys.argv[0] is still "-m" (it becomes __main__.py's path only once the module is found).
if sys.argv[:1] == ["-m"] or os.path.basename(sys.argv[0] if sys.argv else "") == "profiler":
    _install_signal_handlers()

# The float's matrices are a few states wide: a BLAS thread pool buys nothing and its idle
# threads spin against the tick loop and the log writer for the machine's cores. Before numpy
# loads; a value already in the environment is kept.
for _threads in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_threads, "1")

# (E402: these come after the signal handlers and the thread limits on purpose)
from common.errors import InputError, ProfilerError  # noqa: E402
from profiler.cli.common import (  # noqa: E402
    EXIT_ABORTED,
    EXIT_INPUT,
    EXIT_INTERNAL,
    EXIT_NO_RESULT,
    EXIT_NOT_SURFACED,
    EXIT_OK,
    print_summary,
    report_problems,
)
from profiler.cli.compose import LoadedCalibration, build_brain  # noqa: E402

__all__ = ["EXIT_ABORTED", "EXIT_INPUT", "EXIT_INTERNAL", "EXIT_NO_RESULT", "EXIT_NOT_SURFACED", "EXIT_OK",
           "LoadedCalibration", "build_brain", "main", "print_summary"]


def main(argv: list[str] | None = None) -> int:
    if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:  # main() called by another program
        _install_signal_handlers()
    _main_started[0] = True
    if _signals_before_main:
        print(f"profiler: stopped by {_signals_before_main[0]} before anything started", file=sys.stderr)
        _signals_before_main.clear()
        return EXIT_ABORTED
    try:
        from profiler.cli import parser

        args = parser.build().parse_args(argv)
        return args.command_fn(args)
    except SystemExit:
        raise
    except InputError as e:
        report_problems(e, sys.stderr)
        return EXIT_INPUT
    except ProfilerError as e:
        print(f"profiler: {e}", file=sys.stderr)
        from profiler.log import LogError

        # a log that could not be completed once the run had ended or stopped: not a bug
        return EXIT_ABORTED if isinstance(e, LogError) else EXIT_INTERNAL
    except KeyboardInterrupt as e:
        print(f"profiler: interrupted{f' ({e})' if str(e) else ''}", file=sys.stderr)
        return EXIT_ABORTED
    except BrokenPipeError:
        # whoever read our output stopped (`profiler report LOG | head`): not a bug of ours
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError, AttributeError):
            pass  # a stdout without a file descriptor (tests): nothing will flush to a pipe
        return EXIT_OK
    except Exception:
        traceback.print_exc()
        print("profiler: internal error (a bug: please report it with the log); the failsafe "
              "was commanded", file=sys.stderr)
        return EXIT_INTERNAL
