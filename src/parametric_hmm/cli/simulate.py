"""``phmm simulate``: write the built-in simulated data set."""

from __future__ import annotations

from parametric_hmm.cli import options


def register(commands) -> None:
    simulate = commands.add_parser(
        "simulate",
        help="write the built-in simulated data set (training and test MovementSet files)",
        description="Simulates the paper's recording design on the table-top simulator: "
        "pointing and grasping, training on a 3x3 raster (10 repetitions), testing on a "
        "5x7 raster (4 repetitions), 60 Hz. Writes DIR/train.npz and DIR/test.npz.",
    )
    options.add_output_folder(simulate)
    simulate.add_argument(
        "--protocol", choices=("paper",), default="paper", help="design (default: %(default)s)"
    )
    options.add_seed(simulate)
    simulate.add_argument(
        "--marker-noise",
        type=float,
        default=0.001,
        metavar="METRES",
        help="measurement noise per coordinate (default: %(default)s)",
    )
    simulate.set_defaults(run=_run)


def _run(args) -> int:
    from pathlib import Path

    from parametric_hmm.datasets import paper_protocol

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for split, movements in paper_protocol(args.seed, marker_noise=args.marker_noise).items():
        print(f"wrote {movements.save(out / f'{split}.npz')}: {movements!r}")
    return 0
