"""``phmm data ACTION``: inspect movement files (``phmm data info``)."""

from __future__ import annotations

from parametric_hmm.cli import options


def register(commands) -> None:
    data = commands.add_parser("data", help="inspect movement files")
    actions = data.add_subparsers(dest="action", metavar="ACTION")
    actions.required = True
    info = actions.add_parser(
        "info",
        help="summarise a movement file: sequences, labels, settings, rate, lengths",
        description="FILE is a MovementSet .npz, a plain .npy/.npz array file, a CSV "
        "(<point>_x, <point>_y, <point>_z columns) or a C3D file.",
    )
    info.add_argument("file", metavar="FILE", help="movement file")
    options.add_input_rate(info, help="frame rate, for files that do not state one")
    info.set_defaults(run=_run_info)


def _run_info(args) -> int:
    from parametric_hmm.datasets import load_movements

    print(load_movements(args.file, rate=args.rate).summary())
    return 0
