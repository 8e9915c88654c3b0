"""``phmm recognize`` and ``phmm stream``: recognition offline and online."""

from __future__ import annotations

from parametric_hmm.cli import options


def register(commands) -> None:
    _register_recognize(commands)
    _register_stream(commands)


def _register_recognize(commands) -> None:
    recognize = commands.add_parser(
        "recognize",
        help="classify movements and estimate their settings with trained models",
        description="Files ending in .phmm are models (from phmm train), one movement type "
        "each, named by the file name: point.phmm -> 'point'. Every other file is data: a "
        "MovementSet .npz, or one recorded trial (.c3d, .csv, .npy) read by the loaders.",
    )
    recognize.add_argument("files", nargs="+", metavar="MODEL.phmm... DATA...")
    recognize.add_argument("--json", action="store_true", help="print JSON instead of a table")
    options.add_input_rate(
        recognize,
        help="frame rate of recorded trials that do not state one (CSV without time, .npy)",
    )
    options.add_noise(recognize, default=0.0, help="tracker noise per coordinate in data units")
    options.add_progress(recognize)
    options.add_compute(recognize)
    recognize.set_defaults(run=_run_recognize)


def _load_recognizer(paths, noise):
    """A MovementRecognizer of model files, each named by its file name."""
    from pathlib import Path

    import parametric_hmm as ph

    models = {Path(path).stem: ph.load(path) for path in paths}
    return ph.MovementRecognizer(models, observation_noise=noise)


def _run_recognize(args) -> int:
    import json
    from pathlib import Path

    from parametric_hmm.datasets import MovementSet, load_movements

    models = [path for path in args.files if path.endswith(".phmm")]
    inputs = [path for path in args.files if not path.endswith(".phmm")]
    if not models or not inputs:
        raise ValueError("give at least one model file (.phmm) and one data file")
    recognizer = _load_recognizer(models, args.noise)
    sets = {
        path: MovementSet.load(path)
        if path.endswith(".npz")
        else load_movements(path, rate=args.rate)
        for path in inputs
    }
    sources = [
        (path, k, label) for path, data in sets.items() for k, label in enumerate(data.labels)
    ]
    sequences = [X for data in sets.values() for X in data.sequences]
    with options.compute(args) as where:
        results = recognizer.recognize_many(
            sequences, progress=args.progress and len(sequences) > 1, **where
        )
    rows = [
        {
            "file": path,
            "index": k,
            "true_label": true_label,
            "label": result.label,
            "setting": None if result.setting is None else result.setting.tolist(),
            "probabilities": {key: float(v) for key, v in result.probabilities.items()},
        }
        for (path, k, true_label), result in zip(sources, results, strict=True)
    ]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    labels = list(recognizer.models)
    print(
        f"{'file':<20} {'#':>4}  {'true':<8} {'recognized':<10} {'setting':<22} "
        + " ".join(f"P({label})" for label in labels)
    )
    for row in rows:
        print(
            f"{Path(row['file']).name:<20} {row['index']:>4}  {row['true_label']:<8} "
            f"{row['label'] or 'rejected':<10} {options.format_setting(row['setting']):<22} "
            + " ".join(f"{row['probabilities'][k]:.3f}" for k in labels)
        )
    return 0


def _register_stream(commands) -> None:
    stream = commands.add_parser(
        "stream",
        help="replay a recording (or a simulated session) and print movements as they end",
        description="Feeds frames one at a time to a StreamingRecognizer. Without model files "
        "it trains pointing and grasping models on the built-in paper protocol first.",
    )
    source = stream.add_mutually_exclusive_group(required=True)
    source.add_argument(
        "file",
        nargs="?",
        metavar="FILE",
        help="MovementSet .npz whose first sequence is the recording",
    )
    source.add_argument(
        "--simulate", action="store_true", help="a simulated session of movements separated by rest"
    )
    options.add_model_files(stream)
    stream.add_argument(
        "--movements",
        type=int,
        default=10,
        metavar="N",
        help="movements in a simulated session (default: %(default)s)",
    )
    options.add_noise(stream, default=0.03, help="tracker noise per coordinate, data units")
    stream.add_argument(
        "--drop",
        type=float,
        default=0.02,
        metavar="RATE",
        help="fraction of dropped frames when simulating (default: %(default)s)",
    )
    options.add_seed(stream)
    stream.set_defaults(run=_run_stream)


def _run_stream(args) -> int:
    import numpy as np

    import parametric_hmm as ph
    from parametric_hmm.datasets import MovementSet, paper_protocol
    from parametric_hmm.datasets.session import simulate_session

    if args.models:
        recognizer = _load_recognizer(args.models, args.noise)
    else:
        from parametric_hmm.experiments.training import fit_per_type

        print("training pointing and grasping models on the built-in paper protocol ...")
        models = fit_per_type(paper_protocol(seed=args.seed)["train"], ("point", "grasp"))
        recognizer = ph.MovementRecognizer(models, observation_noise=args.noise)
    if args.simulate:
        session = simulate_session(
            args.movements, tracker_noise=args.noise, drop_rate=args.drop, seed=args.seed
        )
        frames, rate, truth = session.frames, session.rate, session.movements
    else:
        recording = MovementSet.load(args.file)
        frames, rate, truth = recording.sequences[0], float(np.atleast_1d(recording.rate)[0]), None
    online = ph.StreamingRecognizer(recognizer, rate=rate)
    print(f"streaming {len(frames)} frames at {rate:g} Hz")
    count = 0
    for index, frame in enumerate(frames):
        for event in online.update(frame):
            line = (
                f"t={index / rate:7.2f} s  {event.label or 'rejected':<8} at "
                f"({options.format_setting(event.setting)})  "
                f"frames {event.start_frame}-{event.end_frame}"
            )
            overlapping = [
                m
                for m in truth or []
                if m.start_frame <= event.end_frame and m.end_frame >= event.start_frame
            ]
            if overlapping:
                actual = overlapping[0]
                line += f"   [true: {actual.label} at ({options.format_setting(actual.setting)})]"
            print(line, flush=True)
            count += 1
    print(f"{count} movements reported" + (f" of {len(truth)}" if truth is not None else ""))
    return 0
