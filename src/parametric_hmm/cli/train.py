"""``phmm train`` and ``phmm synthesize``: model files from data, movements from models."""

from __future__ import annotations

from parametric_hmm.cli import options


def register(commands) -> None:
    _register_train(commands)
    _register_synthesize(commands)


def _register_train(commands) -> None:
    train = commands.add_parser(
        "train",
        help="train a ParametricHMM on one movement type and save it as a model file",
        description="DATA is a MovementSet .npz file (phmm simulate writes them); the settings "
        "of its sequences are their parameters, and repetitions at one setting form an "
        "exemplar. A progress bar runs over the exemplar models.",
    )
    train.add_argument("data", metavar="DATA", help="MovementSet .npz file")
    train.add_argument("--label", required=True, help="movement type to train on, e.g. point")
    train.add_argument(
        "--layout",
        choices=("auto", "grid", "scattered"),
        default="auto",
        help="exemplar layout: a (possibly irregular) grid of settings, scattered settings "
        "(Delaunay), or a grid when the settings form one (default: %(default)s)",
    )
    train.add_argument(
        "--states", type=int, default=20, metavar="N", help="states (default: %(default)s)"
    )
    train.add_argument(
        "--min-duration",
        type=int,
        default=4,
        metavar="FRAMES",
        help="shortest state duration (default: %(default)s)",
    )
    train.add_argument(
        "--max-duration",
        type=int,
        default=6,
        metavar="FRAMES",
        help="longest state duration (default: %(default)s)",
    )
    train.add_argument(
        "--samples",
        type=int,
        default=100,
        metavar="FRAMES",
        help="frames every sequence is resampled to (default: %(default)s)",
    )
    train.add_argument(
        "--covariance",
        choices=("full", "diag", "spherical"),
        default="full",
        help="state covariance type (default: %(default)s)",
    )
    options.add_output_file(train, metavar="MODEL.phmm", help="model file")
    options.add_progress(train)
    train.set_defaults(run=_run_train)


def _run_train(args) -> int:
    import parametric_hmm as ph
    from parametric_hmm.datasets import MovementSet

    movements = MovementSet.load(args.data).select(label=args.label)
    model = ph.ParametricHMM(
        n_states=args.states,
        min_duration=args.min_duration,
        max_duration=args.max_duration,
        n_samples=args.samples,
        covariance_type=args.covariance,
        layout=args.layout,
    ).fit(movements, progress=args.progress)
    ph.save(model, args.out)
    print(
        f"wrote {args.out}: {args.label!r} from {len(movements)} sequences at "
        f"{len(model.exemplar_models_)} settings ({type(model.layout_).__name__})"
    )
    return 0


def _register_synthesize(commands) -> None:
    synthesize = commands.add_parser(
        "synthesize",
        help="synthesize the movement of a model file at a setting, as CSV",
        description="Writes one row per frame and one column per coordinate, named "
        "<point>_x, <point>_y, <point>_z (dim0, dim1, ... when the model has no point "
        "names), at the training frame rate unless --frames or --rate say otherwise.",
    )
    synthesize.add_argument("model", metavar="MODEL.phmm", help="model file from phmm train")
    synthesize.add_argument(
        "--at",
        required=True,
        type=options.setting_argument,
        metavar="P",
        help="setting, comma-separated, e.g. 0.10,0.25 (write --at=-0.1,0.2 for a leading minus)",
    )
    options.add_output_file(synthesize, metavar="CSV", help="output file")
    synthesize.add_argument("--plot", metavar="PNG", help="also draw the synthesis to this image")
    synthesize.add_argument(
        "--point",
        default="index_tip",
        help="point drawn by --plot: a name or an index (default: %(default)s)",
    )
    length = synthesize.add_mutually_exclusive_group()
    length.add_argument("--frames", type=int, metavar="N", help="output length in frames")
    length.add_argument("--rate", type=float, metavar="HZ", help="output frame rate in Hz")
    synthesize.add_argument(
        "--clip",
        action="store_true",
        help="outside the model's range use the nearest allowed setting instead of failing",
    )
    for name, row in (("start", "first"), ("goal", "last")):
        synthesize.add_argument(
            f"--{name}",
            metavar="POINT",
            help=f"pass exactly through this {name} frame: D comma-separated values (nan "
            "where free), or FILE.csv[:ROW], a frame of a CSV with <point>_x... columns "
            f"(columns it lacks are free; default row: the {row})",
        )
    synthesize.set_defaults(run=_run_synthesize)


def _run_synthesize(args) -> int:
    import numpy as np

    import parametric_hmm as ph

    model = ph.load(args.model, kind=ph.ParametricHMM)
    start = _frame_argument(args.start, model, row=0, option="--start")
    goal = _frame_argument(args.goal, model, row=-1, option="--goal")
    trajectory = model.synthesize(
        args.at, start=start, goal=goal, n_frames=args.frames, rate=args.rate, clip=args.clip
    )
    figure = None
    if args.plot:
        from parametric_hmm.plots import plot_synthesis

        point = int(args.point) if args.point.isdigit() else args.point
        figure = plot_synthesis(model, args.at, point=point, clip=args.clip)
    np.savetxt(args.out, trajectory, delimiter=",", header=",".join(_columns(model)), comments="")
    message = f"wrote {args.out}: {len(trajectory)} frames x {trajectory.shape[1]} columns"
    if figure is not None:
        figure.savefig(args.plot)
        message += f", and {args.plot}"
    print(message)
    return 0


def _frame_argument(text, model, *, row: int, option: str):
    """A frame (n_dims,) from ``v0,v1,...`` or ``FILE.csv[:ROW]`` (NaN where free), or None."""
    import numpy as np

    if text is None:
        return None
    path, _, index = text.partition(":") if ".csv" in text.lower() else (text, "", "")
    if path.lower().endswith(".csv"):
        try:
            with open(path, encoding="utf-8") as stream:
                names = stream.readline().strip().split(",")
            table = np.atleast_2d(np.loadtxt(path, delimiter=",", skiprows=1))
            frame = table[int(index) if index else row]
        except (OSError, ValueError, IndexError) as error:
            raise ValueError(f"{option} {text}: {error}") from None
        columns = _columns(model)
        by_name = dict(zip(names, frame, strict=True))
        if not set(by_name) & set(columns):
            raise ValueError(
                f"{option} {text}: no column of the model "
                f"({', '.join(columns[:3])}, ...) in its header"
            )
        return np.array([by_name.get(name, np.nan) for name in columns], dtype=float)
    try:
        values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise ValueError(
            f"{option} must be {model.n_dims} comma-separated numbers "
            f"(nan where free) or FILE.csv[:ROW], got {text!r}"
        ) from None
    if len(values) != model.n_dims:
        raise ValueError(
            f"{option} needs {model.n_dims} values, one per coordinate "
            f"(nan where free), got {len(values)}"
        )
    return values


def _columns(model) -> list[str]:
    """CSV column names: ``<point>_x, <point>_y, ...`` or ``dim0, dim1, ...``."""
    names = model.point_names_
    if not names:
        return [f"dim{k}" for k in range(model.n_dims)]
    n_axes = model.n_dims // len(names)
    axes = "xyz" if n_axes == 3 else [str(k) for k in range(n_axes)]
    return [f"{name}_{axis}" for name in names for axis in axes]
