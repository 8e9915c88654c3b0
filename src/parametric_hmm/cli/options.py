"""Options and argument types that several commands share, each defined once.

A command module calls these instead of spelling the option out again, so
``--out``, ``--seed``, ``--noise`` ... read and behave the same everywhere.
"""

from __future__ import annotations

import argparse
import contextlib
import math
from collections.abc import Iterable
from importlib import import_module


def register_commands(commands, package: str, names: Iterable[str]) -> None:
    """Let each module ``package.name`` add its command(s) to ``commands``.

    Parameters
    ----------
    commands : argparse subparsers action
        Where the modules add their parsers.
    package : str
        Dotted name of the package holding the command modules.
    names : iterable of str
        Module names, in the order their commands appear in ``--help``.
    """
    for name in names:
        import_module(f"{package}.{name}").register(commands)


def add_output_folder(parser: argparse.ArgumentParser, default: str | None = None) -> None:
    """``--out DIR``: where a command writes its results (required without a default)."""
    if default is None:
        parser.add_argument("--out", required=True, metavar="DIR", help="output folder")
    else:
        parser.add_argument(
            "--out", default=default, metavar="DIR", help="output folder (default: %(default)s)"
        )


def add_output_file(parser: argparse.ArgumentParser, *, metavar: str, help: str) -> None:
    """``-o/--out FILE``: the one file a command writes (required)."""
    parser.add_argument("-o", "--out", required=True, metavar=metavar, help=help)


def add_seed(parser: argparse.ArgumentParser, *, help: str = "random seed") -> None:
    """``--seed N``: the seed of everything random in the command (default 0)."""
    parser.add_argument("--seed", type=int, default=0, help=f"{help} (default: %(default)s)")


def add_quick(parser: argparse.ArgumentParser, *, help: str) -> None:
    """``--quick``: the same steps on less data."""
    parser.add_argument("--quick", action="store_true", help=help)


def add_progress(parser: argparse.ArgumentParser) -> None:
    """``--no-progress``: no progress bars (on stderr); sets ``args.progress``."""
    parser.add_argument(
        "--no-progress",
        dest="progress",
        action="store_false",
        help="do not draw progress bars on stderr",
    )


def add_noise(
    parser: argparse.ArgumentParser, *, default: float, help: str, metavar: str = "SIGMA"
) -> None:
    """``--noise SIGMA``: tracker noise per coordinate (a standard deviation)."""
    parser.add_argument(
        "--noise",
        type=float,
        default=default,
        metavar=metavar,
        help=f"{help} (default: %(default)s)",
    )


def add_input_rate(parser: argparse.ArgumentParser, *, help: str) -> None:
    """``--rate HZ``: frame rate of input files that do not state one."""
    parser.add_argument("--rate", type=float, metavar="HZ", help=help)


def add_model_files(parser: argparse.ArgumentParser) -> None:
    """``--models MODEL.phmm...``: trained model files (from ``phmm train``)."""
    parser.add_argument("--models", nargs="+", metavar="MODEL.phmm", help="trained model files")


def add_compute(parser: argparse.ArgumentParser) -> None:
    """``--jobs N`` or ``--scheduler ADDRESS``: where the work runs; see :func:`compute`."""
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--jobs",
        type=int,
        metavar="N",
        help="worker processes on this machine (-1: every core; default: this process only)",
    )
    where.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask cluster: a scheduler address such as tcp://host:8786, or "
        "local:N for N worker processes on this machine (needs the dask extra)",
    )


@contextlib.contextmanager
def compute(args: argparse.Namespace):
    """The ``n_jobs=`` or ``client=`` keyword that ``--jobs``/``--scheduler`` ask for.

    A Dask client is open while the ``with`` block runs and closed after it.
    """
    if args.scheduler is None:
        yield {"n_jobs": args.jobs}
        return
    from parametric_hmm.execution.cluster import connect

    with connect(args.scheduler) as client:
        yield {"client": client}


def setting_argument(text: str) -> tuple[float, ...]:
    """Argument type of a setting written as comma-separated numbers, ``0.10,0.25``."""
    try:
        values = tuple(float(value) for value in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected comma-separated numbers such as 0.10,0.25, got {text!r}"
        ) from None
    if not all(map(math.isfinite, values)):
        raise argparse.ArgumentTypeError(f"the setting must be finite, got {text!r}")
    return values


def format_setting(values) -> str:
    """A setting for printing: ``0.100, 0.250``, or ``-`` for none."""
    return "-" if values is None else ", ".join(f"{v:.3f}" for v in values)
