"""``phmm data ACTION``: inspect movement files (``phmm data info``)."""

from __future__ import annotations

from parametric_hmm.cli import options


def register(commands) -> None:
    data = commands.add_parser("data", help="inspect movement files")
    actions = data.add_subparsers(dest="action", metavar="ACTION")
    actions.required = True
    info = actions.add_parser(
        "info",
        help="summarise a movement file: format, sequences, labels, settings, rate, lengths",
        description="FILE is any format the loaders read, told from its content: C3D, a "
        "Vicon Nexus CSV export, a Qualisys TSV export, an OpenSim TRC, a BVH, a CSV with "
        "<point>_x, <point>_y, <point>_z columns, or NumPy (.npy, .npz, a saved MovementSet).",
    )
    info.add_argument("file", metavar="FILE", help="movement file")
    options.add_input_rate(info, help="frame rate, for files that do not state one")
    info.set_defaults(run=_run_info)


def _run_info(args) -> int:
    from parametric_hmm.datasets import FORMATS, detect_format, load_movements

    print(f"format: {FORMATS[detect_format(args.file)][0]}")
    print(load_movements(args.file, rate=args.rate).summary())
    return 0
