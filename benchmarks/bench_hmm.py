"""LeftRightHMM against hmmlearn's GaussianHMM on the paper setting, in one run.

Paper setting (docs/design.md §1.1): 20 states, durations 4..6 frames, 21
dimensions, full covariances, sequences of 100 frames, 90 training sequences.
The model is made realistic by fitting it (5 Baum-Welch iterations) to 90
sequences sampled from a random smooth model. hmmlearn holds the *same*
model expanded to 120 pseudo-states plus one absorbing sentinel state
(``tests/_expanded.py``), log implementation.

What is timed (median over repeats, milliseconds):

``score``        ours ``score(X)`` (forced end); hmmlearn ``score(X)`` (free end,
                 the same work: 100 frames).
``score_many``   90 sequences: ours ``score_many``; hmmlearn one ``score`` call on
                 the concatenation with ``lengths`` (returns only their sum).
``posteriors``   ours ``posteriors(X)``; hmmlearn ``predict_proba(X)``.
``EM iteration`` over the 90 sequences: ours
                 ``LeftRightHMM(n_iter=1).fit(seqs, init=model)`` (one E-step and
                 one M-step; its ConvergenceWarning silenced); hmmlearn
                 ``GaussianHMM(n_iter=1, init_params="", params="stmc").fit`` from
                 the expanded parameters on the sequences with the sentinel frame
                 appended (101 frames each), so that its E-step has our forced end.
                 hmmlearn's M-step also re-learns the 121x121 transition matrix and
                 121 *untied* Gaussians (ours: 20 tied ones and 20 duration
                 distributions), so it is an upper bound on the pseudo-state
                 Baum-Welch it emulates.

Then a fresh process's ``import parametric_hmm`` plus its first ``score``, with
the numba on-disk cache warm, and once cold (``NUMBA_CACHE_DIR`` set to an
empty temporary folder, so every kernel it needs is compiled).

Run ``python benchmarks/bench_hmm.py`` (``--quick`` for a short run; ``--out FILE``
also writes the figures as JSON for the manual). The machine is shared: the figures
are medians, with the min..max range beside.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import hmmlearn
import numba
import numpy as np
from hmmlearn.hmm import GaussianHMM
from threadpoolctl import threadpool_info, threadpool_limits
from tqdm import tqdm

import parametric_hmm as ph
from parametric_hmm._core import jit

# The expansion lives with the tests that check it against our model.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from _expanded import expand, state_posteriors
from _results import write_results

N_STATES, MIN_DURATION, MAX_DURATION = 20, 4, 6
N_DIMS, N_FRAMES, N_SEQUENCES = 21, 100, 90
TARGETS_MS = {"score": 0.25, "posteriors": 0.45, "score_many": 20.0, "EM iteration": 100.0}
FIRST_SCORE_TARGET_S = 3.0

# Repeats per measurement: (ours, hmmlearn), full run and --quick.
REPEATS = {
    "score": ((300, 20), (50, 3)),
    "score_many": ((30, 5), (5, 1)),
    "posteriors": ((300, 20), (50, 3)),
    "EM iteration": ((9, 3), (3, 1)),
}
FRESH_PROCESS_REPEATS = (5, 2)

# A fresh process: import, build the model from the saved numbers, score once.
FIRST_SCORE_SCRIPT = """
import sys, time
import numpy as np
start = time.perf_counter()
import parametric_hmm as ph
with np.load(sys.argv[1], allow_pickle=False) as saved:
    model = ph.LeftRightHMM.from_parameters(
        saved["means"], saved["covars"], saved["duration_probs"]
    )
    X = saved["X"]
model.score(X)
print(time.perf_counter() - start)
"""


# --------------------------------------------------------------------------
# The model and the data
# --------------------------------------------------------------------------


def true_model(rng):
    """A smooth random movement model: 21 coordinates in metres, ~1 cm noise."""
    steps = rng.normal(scale=0.05, size=(N_STATES, N_DIMS))
    means = np.cumsum(steps, axis=0)
    factors = rng.normal(scale=0.004, size=(N_STATES, N_DIMS, N_DIMS))
    covars = factors @ np.swapaxes(factors, 1, 2) + (0.005**2) * np.eye(N_DIMS)
    probs = np.zeros((N_STATES, MAX_DURATION))
    probs[:, MIN_DURATION - 1 :] = rng.dirichlet(
        np.full(MAX_DURATION - MIN_DURATION + 1, 4.0), N_STATES
    )
    return ph.LeftRightHMM.from_parameters(means, covars, probs)


def sampled_sequences(model, rng):
    """90 sequences of exactly 100 frames sampled from ``model`` (rejection on length)."""
    sequences = []
    while len(sequences) < N_SEQUENCES:
        batch = model.sample(200, random_state=rng)
        sequences += [X for X in batch if len(X) == N_FRAMES]
    return sequences[:N_SEQUENCES]


def fitted_model(sequences):
    """The benchmark model: 5 Baum-Welch iterations from the uniform segmentation."""
    model = ph.LeftRightHMM(
        n_states=N_STATES, min_duration=MIN_DURATION, max_duration=MAX_DURATION, n_iter=5
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ph.ConvergenceWarning)
        return model.fit(sequences)


# --------------------------------------------------------------------------
# Agreement checks
# --------------------------------------------------------------------------


def agreement(model, expanded, sequences):
    """Where both compute the same quantity.

    Returns
    -------
    rows : list of (label, ours, hmmlearn)
        Log-likelihoods in nats.
    posterior_gap : float
        Largest absolute difference between our posteriors of the first
        sequence and hmmlearn's ``predict_proba`` (forced end) summed over
        each state's pseudo-states.
    """
    X = sequences[0]
    hmm = expanded.hmm
    padded = [expanded.with_sentinel(Y) for Y in sequences]
    forced_total = hmm.score(np.concatenate(padded), lengths=[len(Y) for Y in padded])
    rows = [
        ("score_prefix(X) | score(X)", model.score_prefix(X), hmm.score(X)),
        ("score(X) | score(X + s) - log N(s)", model.score(X), expanded.forced_score(X)),
        (
            "sum(score_many) | score(90 x (X + s)) - 90 log N(s)",
            float(model.score_many(sequences).sum()),
            forced_total - len(sequences) * expanded.log_sentinel,
        ),
    ]
    pseudo = hmm.predict_proba(expanded.with_sentinel(X))
    posterior_gap = np.abs(model.posteriors(X) - state_posteriors(expanded, pseudo[:-1])).max()
    return rows, float(posterior_gap)


# --------------------------------------------------------------------------
# Timing
# --------------------------------------------------------------------------


def timings_ms(function, repeats):
    """Wall times of ``repeats`` calls after one warm-up call, in milliseconds."""
    function()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append((time.perf_counter() - start) * 1e3)
    return times


def our_em_iteration(model, sequences):
    def run():
        learner = ph.LeftRightHMM(
            n_states=N_STATES, min_duration=MIN_DURATION, max_duration=MAX_DURATION, n_iter=1
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ph.ConvergenceWarning)
            learner.fit(sequences, init=model)

    return run


def hmmlearn_em_iteration(expanded, sequences):
    padded = [expanded.with_sentinel(X) for X in sequences]
    X_all, lengths = np.concatenate(padded), [len(X) for X in padded]
    source = expanded.hmm

    def run():
        learner = GaussianHMM(
            n_components=source.n_components,
            covariance_type=source.covariance_type,
            n_iter=1,
            init_params="",
            params="stmc",
            implementation="log",
        )
        learner.startprob_ = source.startprob_.copy()
        learner.transmat_ = source.transmat_.copy()
        learner.means_ = source.means_.copy()
        learner.covars_ = source.covars_.copy()
        learner.fit(X_all, lengths)

    return run


def benchmarks(model, expanded, sequences):
    """{operation: (our callable, hmmlearn callable)}."""
    X = sequences[0]
    hmm = expanded.hmm
    X_all, lengths = np.concatenate(sequences), [len(Y) for Y in sequences]
    return {
        "score": (lambda: model.score(X), lambda: hmm.score(X)),
        "score_many": (lambda: model.score_many(sequences), lambda: hmm.score(X_all, lengths)),
        "posteriors": (lambda: model.posteriors(X), lambda: hmm.predict_proba(X)),
        "EM iteration": (
            our_em_iteration(model, sequences),
            hmmlearn_em_iteration(expanded, sequences),
        ),
    }


def fresh_process_seconds(model_file, repeats, cache_dir=None):
    """(in-process import+first score, whole process wall time) of each fresh run, seconds."""
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    results = []
    for _ in range(repeats):
        start = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-c", FIRST_SCORE_SCRIPT, str(model_file)],
            env=env,
            capture_output=True,
            text=True,
            check=True,
        )
        results.append((float(done.stdout.strip()), time.perf_counter() - start))
    return results


# --------------------------------------------------------------------------
# Report
# --------------------------------------------------------------------------


def machine_description():
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as info:
            cpu = next(line.split(":", 1)[1].strip() for line in info if "model name" in line)
    except (OSError, StopIteration):
        pass
    blas = ", ".join(
        f"{pool['internal_api']} {pool.get('version')} {pool.get('architecture')} "
        f"x{pool['num_threads']}"
        for pool in threadpool_info()
    )
    coretype = os.environ.get("OPENBLAS_CORETYPE", "unset")
    load = ", ".join(f"{value:.2f}" for value in os.getloadavg())
    return (
        f"{cpu}, {os.cpu_count()} cores, load average {load}\n"
        f"Python {platform.python_version()}, numpy {np.__version__}, numba {numba.__version__}, "
        f"hmmlearn {hmmlearn.__version__}, backend {jit.BACKEND}\n"
        f"BLAS: {blas}; OPENBLAS_CORETYPE={coretype}"
    )


def spread(times):
    return f"  {min(times):.4g}..{max(times):.4g}"


def verdict(value, target):
    return "yes" if value <= target else "NO"


def report(checks, results, warm, cold):
    rows, posterior_gap = checks
    lines = ["Agreement where the end constraint does not matter (ours | hmmlearn), nats:"]
    for label, ours, theirs in rows:
        lines.append(f"  {label:<52} {ours:.10g} | {theirs:.10g}  |diff| {abs(ours - theirs):.1e}")
    lines.append(
        f"  {'posteriors | predict_proba summed (forced end)':<52} max |diff| {posterior_gap:.1e}"
    )
    header = (
        f"{'operation':<14}{'ours ms':>9}{'(range)':>18}{'hmmlearn ms':>13}{'(range)':>22}"
        f"{'hmmlearn/ours':>15}{'target ms':>11}  met"
    )
    lines += ["", header, "-" * len(header)]
    for name, (ours, theirs) in results.items():
        ours_ms, theirs_ms = statistics.median(ours), statistics.median(theirs)
        lines.append(
            f"{name:<14}{ours_ms:>9.3g}{spread(ours):>18}{theirs_ms:>13.4g}{spread(theirs):>22}"
            f"{theirs_ms / ours_ms:>15.0f}{TARGETS_MS[name]:>11g}  "
            f"{verdict(ours_ms, TARGETS_MS[name])}"
        )
    warm_inner = statistics.median(inner for inner, _ in warm)
    warm_wall = statistics.median(wall for _, wall in warm)
    lines += [
        "",
        "Fresh process, import parametric_hmm + first score (in process / whole process):",
        f"  numba cache warm: {warm_inner:.2f} s / {warm_wall:.2f} s, median of {len(warm)} "
        f"(target {FIRST_SCORE_TARGET_S:g} s: {verdict(warm_inner, FIRST_SCORE_TARGET_S)})",
        f"  numba cache cold: {cold[0][0]:.2f} s / {cold[0][1]:.2f} s (compiles the kernels "
        "score needs)",
    ]
    return "\n".join(lines)


def as_json(checks, results, warm, cold, args, peer_states):
    """The figures of the run as the manual's table reads them (times in ms and s)."""
    rows, posterior_gap = checks
    level = 1 if args.quick else 0
    operations = {}
    for name, (ours, theirs) in results.items():
        ours_ms, theirs_ms = statistics.median(ours), statistics.median(theirs)
        operations[name] = {
            "ours_ms": ours_ms,
            "ours_range_ms": [min(ours), max(ours)],
            "peer_ms": theirs_ms,
            "peer_range_ms": [min(theirs), max(theirs)],
            "peer_over_ours": theirs_ms / ours_ms,
            "target_ms": TARGETS_MS[name],
            "met": ours_ms <= TARGETS_MS[name],
        }
    warm_s = statistics.median(inner for inner, _ in warm)
    return {
        "benchmark": "bench_hmm",
        "peer": "hmmlearn GaussianHMM",
        "settings": {
            "n_states": N_STATES,
            "durations": [MIN_DURATION, MAX_DURATION],
            "n_dims": N_DIMS,
            "n_frames": N_FRAMES,
            "n_sequences": N_SEQUENCES,
            "peer_states": peer_states,
            "repeats": {name: list(REPEATS[name][level]) for name in results},
            "blas_threads": args.blas_threads,
            "backend": jit.BACKEND,
        },
        "operations": operations,
        "first_score": {
            "warm_s": warm_s,
            "warm_process_s": statistics.median(wall for _, wall in warm),
            "warm_repeats": len(warm),
            "cold_s": cold[0][0],
            "cold_process_s": cold[0][1],
            "target_s": FIRST_SCORE_TARGET_S,
            "met": warm_s <= FIRST_SCORE_TARGET_S,
        },
        "agreement": {
            "largest_loglik_diff": max(abs(ours - theirs) for _, ours, theirs in rows),
            "largest_posterior_diff": posterior_gap,
        },
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="few repeats, a short run")
    parser.add_argument("--out", type=Path, help="also write the figures to this JSON file")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--blas-threads",
        type=int,
        default=None,
        help="limit BLAS threads (threadpoolctl) for both libraries; default: leave as is",
    )
    args = parser.parse_args(argv)
    level = 1 if args.quick else 0
    rng = np.random.default_rng(args.seed)

    sequences = sampled_sequences(true_model(rng), rng)
    model = fitted_model(sequences)
    expanded = expand(model)
    checks = agreement(model, expanded, sequences)

    results = {}
    with threadpool_limits(limits=args.blas_threads):
        for name, (ours, theirs) in tqdm(
            benchmarks(model, expanded, sequences).items(), desc="timing", leave=False
        ):
            our_repeats, their_repeats = REPEATS[name][level]
            results[name] = (timings_ms(ours, our_repeats), timings_ms(theirs, their_repeats))

    with tempfile.TemporaryDirectory() as folder:
        model_file = Path(folder) / "model.npz"
        np.savez(
            model_file,
            means=model.means_,
            covars=model.covars_,
            duration_probs=model.duration_probs_,
            X=sequences[0],
        )
        fresh_process_seconds(model_file, 1)  # fills the default cache if it is stale
        warm = fresh_process_seconds(model_file, FRESH_PROCESS_REPEATS[level])
        cold_cache = Path(folder) / "numba-cache"
        cold_cache.mkdir()
        cold = fresh_process_seconds(model_file, 1, cache_dir=str(cold_cache))

    print(
        f"bench_hmm: N={N_STATES}, durations {MIN_DURATION}..{MAX_DURATION}, D={N_DIMS}, "
        f"full covariance, T={N_FRAMES}, {N_SEQUENCES} sequences; hmmlearn on "
        f"{expanded.hmm.n_components} pseudo-states (120 + sentinel), log implementation"
        f"{'; --quick' if args.quick else ''}"
    )
    print(machine_description())
    print(report(checks, results, warm, cold))
    if args.out:
        figures = as_json(checks, results, warm, cold, args, expanded.hmm.n_components)
        write_results(args.out, figures, quick=args.quick, packages=("numba", "hmmlearn"))


if __name__ == "__main__":
    main()
