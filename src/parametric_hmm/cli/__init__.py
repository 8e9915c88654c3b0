"""The ``phmm`` command line: argument parsing only, all work is done by the library.

Layout
------
One module per command or command group; each has a ``register(commands)``
that adds its parser(s) to the ``phmm`` subparsers and sets ``run=`` to a
function ``run(args) -> int`` (the exit code). The library is imported inside
``run``, so ``phmm --help`` stays fast and a missing extra fails only its own
command.

- ``options``: the options several commands share (``--out``, ``--seed``,
  ``--quick``, ``--no-progress``, ``--noise``, ``--rate``, ``--models``) and
  argument types (``setting_argument``); use these, do not spell them again.
- ``simulate``: ``phmm simulate``; ``data``: ``phmm data info``;
  ``train``: ``phmm train``, ``phmm synthesize``; ``recognize``: ``phmm
  recognize``, ``phmm stream``; ``reproduce``: ``phmm reproduce``, ``phmm
  demo``; ``robot``: ``phmm robot-demo``; ``view``: ``phmm view``; ``benchmark/``: ``phmm benchmark
  KIND``, one module per benchmark (``benchmark/lasa.py``).

Adding a command
----------------
Write ``cli/<name>.py`` with ``register(commands)`` (``commands.add_parser``,
options from ``options``, ``set_defaults(run=_run)``) and add ``"<name>"`` to
``COMMANDS`` below. A new benchmark is ``cli/benchmark/<name>.py`` with
``register(kinds)`` and one line in ``BENCHMARKS`` of ``cli/benchmark``; a
new action of ``phmm data`` is a parser added in ``data.register``. Errors
the user can fix (``ValueError``, ``FileNotFoundError``, ``ImportError`` of a
missing extra, ``ConnectionError`` of an unreachable cluster) are printed by
``main`` as ``phmm: error: ...`` with exit code 2; raise them with a message
that says what to do.
"""

from __future__ import annotations

import argparse
import sys

from parametric_hmm.cli.options import register_commands

# Command modules of this package, in the order of `phmm --help`.
COMMANDS = (
    "benchmark",
    "robot",
    "reproduce",
    "recognize",
    "train",
    "simulate",
    "data",
    "view",
)


def build_parser() -> argparse.ArgumentParser:
    """The ``phmm`` parser with every command of ``COMMANDS``."""
    parser = argparse.ArgumentParser(
        prog="phmm", description="Parametric HMMs for movement synthesis and recognition."
    )
    parser.add_argument("--version", action="version", version=_version())
    commands = parser.add_subparsers(dest="command", metavar="COMMAND")
    commands.required = True
    register_commands(commands, __name__, COMMANDS)
    return parser


def _version() -> str:
    from parametric_hmm import __version__

    return f"phmm {__version__}"


def main(argv: list[str] | None = None) -> int:
    """Run ``phmm`` with ``argv`` (default: ``sys.argv[1:]``); returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args) or 0)
    # ImportError: a missing extra; ConnectionError: a cluster that cannot be reached.
    except (ValueError, FileNotFoundError, ImportError, ConnectionError) as error:
        print(f"phmm: error: {error}", file=sys.stderr)
        return 2


__all__ = ["COMMANDS", "build_parser", "main"]
