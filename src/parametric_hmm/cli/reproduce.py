"""``phmm reproduce`` and ``phmm demo``: the paper's evaluation on built-in data."""

from __future__ import annotations

from parametric_hmm.cli import options


def register(commands) -> None:
    reproduce = commands.add_parser(
        "reproduce",
        help="the paper's whole evaluation on built-in simulated data: figures and a report",
        description=(
            "Trains 3x3 and 2x2 PHMMs for pointing and grasping and measures synthesis error, "
            "recognition and noise robustness the way Herzog et al. (BMVC 2008) did; writes "
            "results.json, report.md and PNG figures to --out."
        ),
    )
    options.add_quick(reproduce, help="the same steps on less data (about a minute)")
    options.add_output_folder(reproduce, "results/reproduce")
    options.add_seed(reproduce, help="seed of the simulation and the noise")
    reproduce.add_argument(
        "--data",
        metavar="PATH",
        help="a folder with train.npz and test.npz (MovementSet files, every movement type "
        "in each) instead of the simulated data",
    )
    options.add_progress(reproduce)
    reproduce.set_defaults(run=_run_reproduce)

    demo = commands.add_parser(
        "demo", help="quick reproduction of the paper's evaluation (what `make demo` runs)"
    )
    options.add_output_folder(demo, "results/demo")
    options.add_seed(demo)
    options.add_progress(demo)
    demo.set_defaults(run=_run_demo)


def _run_reproduce(args) -> int:
    from parametric_hmm.experiments.paper import format_summary, run_reproduction

    results = run_reproduction(
        args.out, quick=args.quick, seed=args.seed, data=args.data, progress=args.progress
    )
    print(format_summary(results), end="")
    print(f"results, report and figures in {args.out}")
    return 0


def _run_demo(args) -> int:
    from parametric_hmm.experiments.paper import demo_message, run_reproduction

    results = run_reproduction(args.out, quick=True, seed=args.seed, progress=args.progress)
    print(demo_message(results, args.out), end="")
    return 0
