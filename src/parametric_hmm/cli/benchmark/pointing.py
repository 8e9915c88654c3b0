"""``phmm benchmark pointing``: where real people point (the VR pointing capture)."""

from __future__ import annotations

from parametric_hmm.cli import options


def register(kinds) -> None:
    pointing = kinds.add_parser(
        "pointing",
        help="real people pointing at 27 targets: target recognition, early prediction on the "
        "movement's clock, unsupervised adaptation to each new person and synthesis against "
        "baselines",
        description="Reads a capture in the layout of the modelling-human-pointing study "
        "(raw_data/<participant>/collection_<trial>.csv, participants.csv; not bundled: no "
        'licence). Needs the extra bench: pip install "parametric-hmm[bench]". Writes '
        "results.json, predictions.csv, report.md and figures into --out. Methods that adapt "
        "are also adapted to each test person on their first 5, 10 and all unlabelled trials "
        "and scored on the others (the same with --train/--test).",
    )
    pointing.add_argument(
        "--data", required=True, metavar="DIR", help="folder holding raw_data/ (or raw_data/)"
    )
    pointing.add_argument(
        "--protocol",
        choices=("lopo", "thesis"),
        default="lopo",
        help="lopo: leave one participant out; thesis: 5 folds stratified by target, people "
        "mixed (default: %(default)s)",
    )
    pointing.add_argument(
        "--train", metavar="IDS", help="one split instead: train on these participants (1,2,...)"
    )
    pointing.add_argument("--test", metavar="IDS", help="... and test on these (with --train)")
    pointing.add_argument(
        "--methods",
        metavar="NAMES",
        help="comma-separated methods to run (default: all: head_finger_ray, nearest_posture, "
        "svm_final_frame, promp, phmm_defaults, phmm_pipeline, phmm_personal, ray_adapted, "
        "posture_regressor, ktm, ktm_head_coupled, pointing (recommended))",
    )
    options.add_output_folder(pointing, "results/pointing")
    options.add_quick(pointing, help="a smoke run: 2 folds, small models (not a measurement)")
    options.add_progress(pointing)
    options.add_compute(pointing)
    pointing.set_defaults(run=_run)


def _run(args) -> int:
    from parametric_hmm.experiments.pointing.benchmark import run_pointing_benchmark
    from parametric_hmm.experiments.pointing.registry import specs_named

    specs = None if args.methods is None else specs_named(args.methods.split(","))
    with options.compute(args) as where:
        run_pointing_benchmark(
            args.data,
            protocol=args.protocol,
            train=args.train,
            test=args.test,
            out=args.out,
            quick=args.quick,
            specs=specs,
            progress=args.progress,
            **where,
        )
    with open(f"{args.out}/report.md", encoding="utf-8") as report:
        print(report.read(), end="")
    return 0
