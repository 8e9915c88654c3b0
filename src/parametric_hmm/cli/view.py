"""``phmm view``: a local web page to explore model files and recognize recordings."""

from __future__ import annotations

from parametric_hmm.cli import options


def register(commands) -> None:
    view = commands.add_parser(
        "view",
        help="explore model files in the browser: drag the setting, watch the movement, "
        "recognize recordings",
        description="Starts a local web server with a page that draws the setting plane of "
        "the models (click or drag to synthesize), animates the movement as a 3-D skeleton "
        "with the fingertip's +-sigma band, and recognizes the recordings of --data. It prints "
        "the page's address and opens it in the browser. The JSON API the page uses "
        "(/api/models, /api/synthesize, /api/recognize) is open to scripts too. "
        'Needs the extra viewer: pip install "parametric-hmm[viewer]".',
    )
    view.add_argument(
        "models",
        nargs="+",
        metavar="MODEL.phmm",
        help="model files from phmm train, one per movement type (point.phmm is 'point')",
    )
    view.add_argument(
        "--data", metavar="FILE.npz", help="recordings to recognize: a MovementSet .npz file"
    )
    view.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to listen on (default: %(default)s, this computer only); any other "
        "address, e.g. 0.0.0.0, lets other machines on the network use the viewer: only "
        "choose one on purpose",
    )
    view.add_argument(
        "--port",
        type=int,
        default=8050,
        help="TCP port (default: %(default)s; 0 picks a free one)",
    )
    view.add_argument(
        "--no-browser",
        dest="browser",
        action="store_false",
        help="only print the address, do not open a browser",
    )
    options.add_noise(
        view, default=0.0, help="tracker noise per coordinate assumed when recognizing"
    )
    view.set_defaults(run=_run)


def _run(args) -> int:
    from parametric_hmm.datasets import MovementSet
    from parametric_hmm.viewer import load_models, serve

    models = load_models(args.models)
    recordings = MovementSet.load(args.data) if args.data else None
    serve(
        models,
        recordings,
        host=args.host,
        port=args.port,
        open_browser=args.browser,
        observation_noise=args.noise,
    )
    return 0
