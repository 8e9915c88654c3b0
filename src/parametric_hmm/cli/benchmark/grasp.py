"""``phmm benchmark grasp``: cube size from the first frames of real people's reaches."""

from __future__ import annotations

from parametric_hmm.cli import options


def register(kinds) -> None:
    grasp = kinds.add_parser(
        "grasp",
        help="real people grasping cubes of 3 sizes: size recognition early in the reach, "
        "across people, against the published method and baselines",
        description="Reads the reach-to-grasp capture of Dagioglou et al. 2022 "
        "(dataset/data/P<i>/, dataset/RtG_onset_end.csv; not bundled). Needs the extra bench. "
        "Writes results.json, predictions.csv, report.md and figures into --out.",
    )
    grasp.add_argument("--data", required=True, metavar="DIR", help="folder holding dataset/")
    grasp.add_argument(
        "--protocol",
        choices=("lopo", "mixed"),
        default="lopo",
        help="lopo: leave one participant out; mixed: 5 folds stratified by size, people "
        "mixed (default: %(default)s)",
    )
    grasp.add_argument("--train", metavar="IDS", help="one split instead: train on these (1,2,..)")
    grasp.add_argument("--test", metavar="IDS", help="... and test on these (with --train)")
    grasp.add_argument("--methods", metavar="NAMES", help="comma-separated methods (default all)")
    options.add_output_folder(grasp, "results/grasp")
    options.add_quick(grasp, help="a smoke run: 2 folds, the PHMM and Extra Trees")
    grasp.add_argument("--jobs", type=int, default=None, metavar="N",
                       help="worker processes (-1: every core)")  # fmt: skip
    grasp.set_defaults(run=_run)


def _run(args) -> int:
    from parametric_hmm.experiments.grasp.benchmark import run_grasp_benchmark

    def ids(text):
        return None if text is None else [t for t in text.split(",") if t]

    run_grasp_benchmark(
        args.data,
        protocol=args.protocol,
        train=ids(args.train),
        test=ids(args.test),
        methods=ids(args.methods),
        out=args.out,
        quick=args.quick,
        n_jobs=args.jobs,
    )
    with open(f"{args.out}/report.md", encoding="utf-8") as report:
        print(report.read(), end="")
    return 0
