"""The whole robot demo (``phmm robot-demo``): learn, execute, interact, draw, report."""

from __future__ import annotations

import json
from functools import partial
from pathlib import Path

import numpy as np

from parametric_hmm.experiments.robot.demonstrations import ExemplarBlend, record_demonstrations
from parametric_hmm.experiments.robot.execution import evaluate_methods, summarize_trials
from parametric_hmm.experiments.robot.frames import KINDS, RATE, TableTransform
from parametric_hmm.experiments.robot.interaction import SessionReport, place_objects, run_session
from parametric_hmm.experiments.robot.paths import ik_trajectory
from parametric_hmm.experiments.robot.pictures import (
    FrameRecorder,
    plot_joint_trajectories,
    save_gif,
    save_strip,
)
from parametric_hmm.experiments.robot.policies import PHMMPolicy
from parametric_hmm.experiments.robot.world import HOME_POSE, PandaWorld, require_pybullet
from parametric_hmm.experiments.timing import Stopwatch
from parametric_hmm.experiments.training import fit_per_type

METHODS = {
    "phmm": "PHMM, joint space",
    "phmm_hand": "PHMM, joint + hand space, IK-projected",
    "blend": "bilinear blend of exemplar means",
    "ik": "direct IK, straight path (ceiling)",
}
"""Names of the compared methods, as they appear in the results."""


def train_human_recognizer(train, *, noise: float, rate: float = RATE, progress: bool = False):
    """Pointing and grasping PHMMs on the person's training set, as a streaming recognizer.

    Parameters
    ----------
    train : MovementSet
        The person's training movements (e.g. ``paper_protocol()["train"]``).
    noise : float
        Tracker noise assumed by the recognizer, metres per coordinate.
    rate : float, default RATE
        Hz.
    progress : bool, default False

    Returns
    -------
    StreamingRecognizer
    """
    from parametric_hmm import MovementRecognizer, StreamingRecognizer

    models = fit_per_type(train, ("point", "grasp"), progress=progress)
    return StreamingRecognizer(MovementRecognizer(models, observation_noise=noise), rate)


def run_robot_demo(
    out: str | Path,
    *,
    n_objects: int = 5,
    noise: float = 0.03,
    seed: int = 0,
    repetitions: int = 10,
    progress: bool = True,
) -> dict:
    """The whole robot demo: learn, execute at the test raster, interact, draw.

    1. Demonstrate grasping and pointing to the robot at the 3×3 training
       raster (``repetitions`` each), train the PHMMs and the blending
       baseline.
    2. Execute every method at the 5×7 test raster and measure reach error,
       grasp success, joint limits and peak jerk (:func:`summarize_trials`).
    3. Train the person's pointing and grasping PHMMs on the simulated paper
       protocol, and run an interaction session with ``n_objects`` objects
       and tracker noise ``noise``.
    4. Write ``results.json``, ``report.md``, ``robot_strip.png``,
       ``robot_session.gif`` and ``robot_joints.png`` into ``out``.

    Parameters
    ----------
    out : str or Path
        Output folder (created).
    n_objects : int, default 5
    noise : float, default 0.03
        Tracker noise, metres per coordinate.
    seed : int, default 0
    repetitions : int, default 10
        Demonstrations per raster position and movement type.
    progress : bool, default True
        Progress bars.

    Returns
    -------
    dict
        What ``results.json`` holds: ``summary``, ``trials``, ``session``,
        ``timings`` (seconds), ``settings``, ``versions``.
    """
    from parametric_hmm.datasets import table_raster

    pybullet = require_pybullet()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    transform = TableTransform.from_raster(table_raster(3, 3))
    train_raster = transform.to_robot(table_raster(3, 3))
    test_raster = transform.to_robot(table_raster(5, 7))
    watch = Stopwatch()
    with PandaWorld(box_position=None) as kinematics, PandaWorld() as world:
        policies, trials = _learn_and_execute(
            kinematics, world, train_raster, test_raster, repetitions, seed, progress, watch
        )
        between, joints = _joint_examples(policies["grasp"], train_raster, test_raster)
        session, recorder, final = _interact(
            kinematics,
            world,
            transform,
            policies["grasp"]["phmm_hand"].func,
            n_objects=n_objects,
            noise=noise,
            seed=seed,
            progress=progress,
            watch=watch,
        )
    _write_pictures(out, session, recorder, final, joints, between)
    watch.lap("pictures")

    results = {
        "summary": summarize_trials(trials),
        "methods": METHODS,
        "trials": [t.__dict__ for t in trials],
        "session": _session_results(session),
        "timings": {name: round(seconds, 2) for name, seconds in watch.laps.items()},
        "settings": {
            "seed": seed,
            "n_objects": n_objects,
            "noise": noise,
            "repetitions": repetitions,
            "rate": RATE,
            "transform": transform.__dict__,
        },
        "versions": {
            "parametric_hmm": _version(),
            "pybullet": str(pybullet.getAPIVersion()),
            "numpy": np.__version__,
        },
    }
    (out / "results.json").write_text(json.dumps(results, indent=2, allow_nan=True))
    (out / "report.md").write_text(format_report(results))
    return results


def _learn_and_execute(
    kinematics, world, train_raster, test_raster, repetitions, seed, progress, watch
):
    """Steps 1 and 2: every method of :data:`METHODS` per movement type, executed and measured.

    Returns
    -------
    policies : dict
        ``policies[kind][method]``: table position (robot frame) -> trajectory.
    trials : list of ReachTrial
    """
    policies, trials = {}, []
    for i, kind in enumerate(KINDS):
        demos = record_demonstrations(
            kinematics,
            kind,
            train_raster,
            repetitions=repetitions,
            seed=seed + i,
            progress=progress,
        )
        watch.lap(f"demonstrate_{kind}")
        # A PHMM reach starts at the arm's configuration: home, as the demonstrations.
        joint_policy = PHMMPolicy(kinematics, demos)
        hand_policy = PHMMPolicy(kinematics, demos, hand_space=True)
        policies[kind] = {
            "phmm": partial(joint_policy.trajectory, start=HOME_POSE),
            "phmm_hand": partial(hand_policy.trajectory, start=HOME_POSE),
            "blend": ExemplarBlend(demos).synthesize,
            "ik": lambda p, kind=kind: ik_trajectory(kinematics, kind, p),
        }
        watch.lap(f"train_{kind}")
        trials += evaluate_methods(world, policies[kind], kind, test_raster, progress=progress)
        watch.lap(f"execute_{kind}")
    return policies, trials


def _joint_examples(grasp_policies, train_raster, test_raster):
    """Every method's grasp at the test position nearest the middle of four exemplars."""
    middle = (train_raster[0] + train_raster[4]) / 2
    between = test_raster[np.argmin(np.linalg.norm(test_raster - middle, axis=1))]
    return between, {METHODS[name]: grasp_policies[name](between) for name in METHODS}


def _interact(kinematics, world, transform, grasp, *, n_objects, noise, seed, progress, watch):
    """Step 3: the person's recognizer, then a recorded interaction session.

    Returns
    -------
    session : SessionReport
    recorder : FrameRecorder
        The camera frames of the first object's pick.
    final : ndarray of shape (h, w, 3)
        The scene at the end.
    """
    from parametric_hmm.datasets import TABLE_REGION, paper_protocol

    streaming = train_human_recognizer(
        paper_protocol(seed)["train"], noise=noise, progress=progress
    )
    watch.lap("train_person_models")
    objects = place_objects(n_objects, TABLE_REGION, seed=seed)
    recorder = FrameRecorder(world)
    session = run_session(
        world,
        kinematics,
        streaming,
        grasp,
        transform,
        objects,
        noise=noise,
        seed=seed,
        on_frame=recorder,
    )
    final = world.render()
    watch.lap("session")
    return session, recorder, final


def _write_pictures(out: Path, session: SessionReport, recorder, final, joints, between):
    """Step 4: the picture strip, the animation and the joint-angle plot."""
    ending = "all objects cleared" if session.success_rate == 1.0 else "end of the session"
    save_strip([*recorder.key_frames(), (ending, final)], out / "robot_strip.png")
    save_gif(recorder.frames, out / "robot_session.gif")
    title = f"grasp at ({between[0]:.3f}, {between[1]:.3f}) m, between four exemplars"
    plot_joint_trajectories(joints, title=title).savefig(out / "robot_joints.png", dpi=110)


def _session_results(session: SessionReport) -> dict:
    """The session as plain JSON values."""
    return {
        "success_rate": session.success_rate,
        "noise": session.noise,
        "objects": session.objects.tolist(),
        "picks": [
            {**p.__dict__, "correct": p.correct, "success": p.success} for p in session.picks
        ],
    }


def _version() -> str:
    import parametric_hmm

    return parametric_hmm.__version__


def methods_table(results: dict) -> list[str]:
    """Lines of the Markdown table of every movement and method of a robot demo's results."""
    lines = [
        "| movement | method | reach error, mean / max (cm) | grasp success "
        "| within joint limits | peak jerk, median (rad/s³) |",
        "|---|---|---|---|---|---|",
    ]
    for kind, methods in results["summary"].items():
        for name, entry in methods.items():
            success = f"{entry['grasp_success']:.0%}" if "grasp_success" in entry else "-"
            lines.append(
                f"| {kind} | {results['methods'][name]} | "
                f"{entry['reach_error_cm_mean']:.2f} / {entry['reach_error_cm_max']:.2f} | "
                f"{success} | {entry['within_limits']:.0%} | {entry['peak_jerk_median']:.0f} |"
            )
    return lines


def format_report(results: dict) -> str:
    """The robot demo's results as Markdown tables (what ``phmm robot-demo`` prints)."""
    lines = methods_table(results)
    session = results["session"]
    lines += [
        "",
        f"Interaction session: {len(session['picks'])} objects, tracker noise "
        f"{100 * session['noise']:.0f} cm per coordinate.",
        "",
        "| object | recognized as | position error (cm) | picked | lifted | in box |",
        "|---|---|---|---|---|---|",
    ]
    for pick in session["picks"]:
        error = pick["position_error"]
        lines.append(
            f"| {pick['target']} | {pick['label']} | "
            f"{'-' if error != error else f'{100 * error:.1f}'} | "
            f"{_chosen(pick)} | "
            f"{'yes' if pick['lifted'] else 'no'} | {'yes' if pick['in_box'] else 'no'} |"
        )
    lines += ["", f"End-to-end success rate: {session['success_rate']:.0%}", ""]
    return "\n".join(lines)


def _chosen(pick: dict) -> str:
    if pick["chosen"] is None:
        return "-"
    return f"{pick['chosen']} ({'right' if pick['correct'] else 'wrong'})"
