"""``phmm robot-demo``: learned movements drive a simulated robot arm."""

from __future__ import annotations

from parametric_hmm.cli import options


def register(commands) -> None:
    demo = commands.add_parser(
        "robot-demo",
        help="learned movements drive a simulated Franka Panda; a pointing person directs it",
        description='Needs the extra robot: pip install "parametric-hmm[robot]".',
    )
    options.add_output_folder(demo, "results/robot")
    demo.add_argument(
        "--objects",
        type=int,
        default=5,
        metavar="N",
        help="objects on the table in the interaction session (default: %(default)s)",
    )
    options.add_noise(
        demo, default=0.03, metavar="METRES", help="tracker noise per coordinate, metres"
    )
    options.add_seed(demo)
    options.add_progress(demo)
    demo.set_defaults(run=_run)


def _run(args) -> int:
    from parametric_hmm.experiments.robot import format_report, run_robot_demo

    results = run_robot_demo(
        args.out, n_objects=args.objects, noise=args.noise, seed=args.seed, progress=args.progress
    )
    print(format_report(results), end="")
    print(f"results, report and pictures in {args.out}")
    return 0
