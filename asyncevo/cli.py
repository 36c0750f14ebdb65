"""The ``asyncevo`` console script: one subcommand per module in :mod:`asyncevo.commands`."""

from __future__ import annotations

import os

# One BLAS thread per process, set before numpy loads: the virtual cluster's real parallelism comes
# from worker processes, and multi-threaded BLAS on small CMA-ES matrices only fights them for the
# cores (measured: up to 8x slower learner steps on a loaded 2-core machine). Users can override it.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import errno  # noqa: E402
import importlib  # noqa: E402
import sys  # noqa: E402
from collections.abc import Sequence  # noqa: E402
from typing import NoReturn  # noqa: E402

from asyncevo import __version__  # noqa: E402
from asyncevo.errors import UserError  # noqa: E402

# subcommand -> (module under asyncevo.commands, one-line help). Modules define
# ``add_arguments(parser)`` and ``run(args) -> int``; all are imported when the parser is built, so
# each keeps its heavy imports (the engine, PyBullet, numba, plotly) inside ``run``.
COMMANDS: dict[str, tuple[str, str]] = {
    "run": ("run", "run one study (a scenario TOML) into a run directory"),
    "resume": ("resume", "finish an interrupted run from its records"),
    "sweep": ("sweep", "run a grid of scenarios over replicate seeds into one sweep directory"),
    "verify": ("verify", "check a run: re-run it from its records, recompute a sample of results, check every record"),
    "retime": ("retime", "re-time a run's work on other clusters, or analyse an external schedule trace"),
    "replay": ("retime", "old name of verify (replay RUN --verify) and retime (replay RUN --cores M ...)"),
    "show": ("show", "look at a body, a robot or a recorded run"),
    "report": ("report", "write an interactive HTML report of a run, several runs or a sweep"),
    "figures": ("figures", "write every figure and table of a run or a sweep as paper-ready PDF/SVG/PNG and CSV files"),
    "bench": ("bench", "run benchmarks, print their figures and write them as JSON"),
}


class _Parser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line, as every other error of the command line: the
    problem and where the fix is (the command's --help), without the usage block. Its subcommands'
    parsers are of this class too (argparse makes them of their parent's class)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}; see {self.prog} --help\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="asyncevo",
        description="Synchrony in joint robot body + controller evolution, on a virtual cluster.",
    )
    parser.add_argument("--version", action="version", version=f"asyncevo {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        mod = importlib.import_module(f"asyncevo.commands.{module}")
        p = sub.add_parser(name, help=help_text, description=help_text)
        mod.add_arguments(p)
        p.set_defaults(_module=mod)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    try:
        return _main(argv)
    except KeyboardInterrupt:  # while plug-ins load or the parser is built (~0.3 s): before any command wrote anything
        print("asyncevo: interrupted by SIGINT before the command started; nothing was written", file=sys.stderr)
        return 128 + 2


def _main(argv: Sequence[str] | None) -> int:
    from asyncevo.plugins import load_plugins

    try:
        load_plugins()  # before the parser: its choices (--executor, --dispatch) read the registries
    except UserError as exc:
        print(f"asyncevo: error: {exc}", file=sys.stderr)
        return 2
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    from asyncevo.interrupts import as_interrupted, install

    install()
    try:
        return int(args._module.run(args) or 0)
    except UserError as exc:
        print(f"asyncevo {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        stop = as_interrupted(exc)
        print(f"asyncevo {args.command}: interrupted by {stop.name}{'; ' + stop.note if stop.note else ''}", file=sys.stderr)
        return stop.exit_code
    except BrokenPipeError:
        _quiet_stdout()  # the reader (e.g. ``| head``) has gone: end quietly, as a Unix filter does
        return 128 + 13  # as if ended by SIGPIPE
    except OSError as exc:  # what the system refused (a full disk, a path through a file, ...): one line, no traceback
        print(f"asyncevo {args.command}: error: {os_error_line(exc)}", file=sys.stderr)
        return 2


_DISK_FIX = "free space or choose a writable place"
_PATH_FIXES = {  # errno -> what would fix it, for the refusals of a path rather than of the disk
    errno.ENOTDIR: "a part of the path is a file, not a folder: choose another path",
    errno.EISDIR: "a folder stands where a file is to be written: move it away or choose another path",
    errno.ENAMETOOLONG: "choose a shorter name",
    errno.ENOENT: "a folder of the path does not exist: create it or choose another path",
    errno.EEXIST: "something is in the way: move it away or choose another path",
    errno.ELOOP: "a symbolic link of the path loops: fix the link",
}


def os_error_line(exc: OSError) -> str:
    """One line for an OSError reaching the command line: what the system said, the path it said it of
    (a rename's destination, not its temporary source), that nothing written before is lost, and the fix."""
    from asyncevo.record.disk import DISK_ERRNOS  # (polars with it: loaded only when an error is shown)

    path = exc.filename2 or exc.filename
    where = f" ({os.fsdecode(path)})" if path else ""
    fix = _DISK_FIX if exc.errno in DISK_ERRNOS else _PATH_FIXES.get(exc.errno, "check the path")
    if exc.errno in (errno.EACCES, errno.EPERM) and path and _unreadable(os.fsdecode(path)):
        fix = "it may not be read: make it readable (chmod u+r)"  # a refused read, not a full or read-only disk
    return f"{exc.strerror or exc}{where}; what was written before is kept; {fix} and run the command again"


def _unreadable(path: str) -> bool:
    """Whether ``path`` is a file (or folder) this process may not read (a refused read, not a refused write)."""
    return os.path.exists(path) and not os.access(path, os.R_OK)


def _quiet_stdout() -> None:
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
