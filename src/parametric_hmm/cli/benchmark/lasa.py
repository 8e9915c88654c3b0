"""``phmm benchmark lasa``: LASA handwriting against ProMP/DMP."""

from __future__ import annotations

from parametric_hmm.cli import options


def register(kinds) -> None:
    lasa = kinds.add_parser(
        "lasa",
        help="LASA handwriting: leave-one-out synthesis vs ProMP/DMP, and shape recognition",
        description='Needs the extras lasa and bench: pip install "parametric-hmm[lasa,bench]".',
    )
    lasa.add_argument(
        "--shapes",
        nargs="+",
        metavar="SHAPE",
        help="LASA shape names, space- or comma-separated (default: all 30)",
    )
    options.add_output_folder(lasa, "results/lasa")
    options.add_progress(lasa)
    options.add_compute(lasa)
    lasa.set_defaults(run=_run)


def _run(args) -> int:
    from parametric_hmm.experiments.lasa import run_lasa_benchmark

    shapes = None
    if args.shapes:
        shapes = [name for names in args.shapes for name in names.split(",") if name]
    with options.compute(args) as where:
        run_lasa_benchmark(shapes, args.out, progress=args.progress, **where)
    with open(f"{args.out}/results.md", encoding="utf-8") as report:
        print(report.read(), end="")
    return 0
