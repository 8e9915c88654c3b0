"""``phmm benchmark KIND``: benchmarks on real data against peer methods.

One module per benchmark, each with ``register(kinds)``; a new benchmark is
a module here and one line in ``BENCHMARKS``.
"""

from __future__ import annotations

from parametric_hmm.cli.options import register_commands

# Benchmark modules of this package, in the order of `phmm benchmark --help`.
BENCHMARKS = ("grasp", "lasa", "pointing")


def register(commands) -> None:
    benchmark = commands.add_parser(
        "benchmark", help="benchmarks on real data against peer methods"
    )
    kinds = benchmark.add_subparsers(dest="benchmark", metavar="BENCHMARK")
    kinds.required = True
    register_commands(kinds, __name__, BENCHMARKS)
