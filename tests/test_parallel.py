"""n_jobs: threads and processes give exactly the serial results, in input order, from
a script without a main guard, from standard input and in IPython."""

import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import parametric_hmm as ph
from conftest import reach, training_set
from parametric_hmm.datasets import load_sequence
from parametric_hmm.execution.local import (
    Each,
    chunk_slices,
    effective_n_jobs,
    map_chunks,
)
from parametric_hmm.execution.shared import publish, resolve


def _tag(shared, chunk):
    """A chunk function that shows which items it saw, with the shared object."""
    return [(shared, item, len(chunk)) for item in chunk]


def _one_short(shared, chunk):
    return chunk[:-1]


def _movements(n=12, seed=3):
    rng = np.random.default_rng(seed)
    kinds = ["point", "grasp"] * (n // 2)
    return [reach(rng.uniform([0.0, 0.2], [0.8, 0.5]), rng=rng, kind=k) for k in kinds]


def _same_recognitions(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        assert x.label == y.label
        assert x.log_likelihoods == y.log_likelihoods
        assert x.probabilities == y.probabilities
        for label in x.settings:
            np.testing.assert_array_equal(x.settings[label], y.settings[label])


@pytest.fixture(scope="module")
def recognizer(toy_point_model, toy_grasp_model):
    return ph.MovementRecognizer({"point": toy_point_model, "grasp": toy_grasp_model})


def test_effective_n_jobs_counts_every_core_for_minus_one():
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    assert effective_n_jobs(None) == 1
    assert effective_n_jobs(3) == 3
    assert effective_n_jobs(-1) == cores
    assert effective_n_jobs(-2) == max(1, cores - 1)
    assert effective_n_jobs(-1000) == 1


@pytest.mark.parametrize("bad", [0, 1.5, True, "2"])
def test_effective_n_jobs_refuses_what_is_not_a_worker_count(bad):
    with pytest.raises(ValueError, match="n_jobs must be a positive number of workers"):
        effective_n_jobs(bad)


@given(st.integers(0, 200), st.integers(1, 50))
def test_chunk_slices_cover_the_items_in_order_in_near_equal_pieces(n_items, n_chunks):
    slices = chunk_slices(n_items, n_chunks)
    covered = [i for s in slices for i in range(s.start, s.stop)]
    assert covered == list(range(n_items))
    assert len(slices) <= n_chunks
    sizes = [s.stop - s.start for s in slices]
    assert all(size > 0 for size in sizes)
    if sizes:
        assert max(sizes) - min(sizes) <= 1


@pytest.mark.parametrize("prefer", ["threads", "processes"])
@pytest.mark.parametrize("chunk_size", [None, 1, 4])
def test_map_chunks_returns_each_items_result_in_input_order(prefer, chunk_size):
    items = list(range(23))
    results = map_chunks(
        _tag, items, shared="models", n_jobs=2, prefer=prefer, chunk_size=chunk_size
    )
    assert [item for _, item, _ in results] == items
    assert {shared for shared, _, _ in results} == {"models"}
    if chunk_size is not None:
        assert max(size for _, _, size in results) <= chunk_size


def test_map_chunks_serial_is_one_batch_call():
    results = map_chunks(_tag, list(range(7)), shared=0)
    assert [size for _, _, size in results] == [7] * 7


@pytest.mark.parametrize("prefer", ["threads", "processes"])
def test_map_chunks_refuses_a_chunk_function_that_drops_results(prefer):
    with pytest.raises(RuntimeError, match="must return one result per item"):
        map_chunks(_one_short, list(range(10)), n_jobs=2, prefer=prefer)


def test_map_chunks_refuses_an_unknown_worker_kind_and_bad_chunk_size():
    with pytest.raises(ValueError, match="prefer must be one of"):
        map_chunks(_tag, [1, 2], n_jobs=2, prefer="fibres")
    with pytest.raises(ValueError, match="chunk_size must be a positive number"):
        map_chunks(_tag, [1, 2], n_jobs=2, chunk_size=0)


def test_score_many_in_threads_equals_serial_exactly(toy_point_model):
    model = toy_point_model.model_at([0.3, 0.3])
    sequences = [ph.resample(X, 100) for X in _movements(30)]
    serial = model.score_many(sequences)
    for n_jobs in (2, -1):
        np.testing.assert_array_equal(model.score_many(sequences, n_jobs=n_jobs), serial)
    # And each value is the single-sequence score (independent of the batching).
    np.testing.assert_array_equal(serial, [model.score(X) for X in sequences])


def test_recognize_many_in_processes_equals_serial_exactly(recognizer):
    movements = _movements(12)
    serial = recognizer.recognize_many(movements)
    _same_recognitions(recognizer.recognize_many(movements, n_jobs=2), serial)
    _same_recognitions(recognizer.recognize_many(movements, n_jobs=-1, chunk_size=5), serial)


def test_recognize_many_reads_paths_on_the_workers(recognizer, tmp_path):
    movements = _movements(6)
    paths = []
    for k, X in enumerate(movements):
        paths.append(tmp_path / f"movement_{k}.npy")
        np.save(paths[-1], X)
    serial = recognizer.recognize_many(movements)
    read = load_sequence
    _same_recognitions(recognizer.recognize_many(paths, load=read, rate=60.0, n_jobs=2), serial)
    mixed = [str(paths[0]), *movements[1:]]
    _same_recognitions(recognizer.recognize_many(mixed, load=read, rate=60.0), serial)


def test_recognize_many_of_paths_without_a_reader_says_which_to_pass(recognizer, tmp_path):
    np.save(tmp_path / "one.npy", _movements(2)[0])
    with pytest.raises(TypeError, match=r"load=parametric_hmm\.datasets\.load_sequence"):
        recognizer.recognize_many([tmp_path / "one.npy"])


def test_recognize_many_in_processes_raises_the_workers_error(recognizer):
    movements = _movements(4)
    movements[2] = movements[2][:, :2]
    with pytest.raises(ValueError, match="has 2 dimensions, the model expects 3"):
        recognizer.recognize_many(movements, n_jobs=2)


def test_load_sequence_refuses_a_file_of_several_movements(tmp_path):
    path = tmp_path / "two.npz"
    np.savez(path, a=_movements(2)[0], b=_movements(2)[1])
    with pytest.raises(ValueError, match="holds 2 movements; a path stands for one movement"):
        load_sequence(path, rate=60.0)
    np.save(tmp_path / "one.npy", _movements(2)[0])
    np.testing.assert_array_equal(load_sequence(tmp_path / "one.npy", 60.0), _movements(2)[0])


def test_each_loads_paths_only_when_asked(tmp_path):
    np.save(tmp_path / "one.npy", np.zeros((3, 3)))
    assert Each(_shape_of)(None, [str(tmp_path / "one.npy")]) == [None]
    assert Each(_shape_of, load=load_sequence, rate=1.0)(None, [str(tmp_path / "one.npy")]) == [
        (3, 3)
    ]


def _shape_of(shared, item):
    return getattr(item, "shape", None)


def test_baum_welch_with_threads_gives_the_serial_model():
    sequences, _ = training_set("point", repetitions=4)
    options = dict(n_states=10, min_duration=8, max_duration=12)
    serial = ph.LeftRightHMM(**options).fit(sequences)
    threaded = ph.LeftRightHMM(**options).fit(sequences, n_jobs=2)
    np.testing.assert_array_equal(serial.means_, threaded.means_)
    np.testing.assert_array_equal(serial.covars_, threaded.covars_)
    np.testing.assert_array_equal(serial.duration_probs_, threaded.duration_probs_)
    assert serial.log_likelihood_history_ == threaded.log_likelihood_history_


def test_fit_with_threads_gives_the_serial_exemplar_models():
    sequences, parameters = training_set("point", repetitions=4)
    options = dict(n_states=10, min_duration=8, max_duration=12, n_samples=None)
    serial = ph.ParametricHMM(**options).fit(sequences, parameters)
    threaded = ph.ParametricHMM(**options).fit(sequences, parameters, n_jobs=2)
    models = zip(
        [serial.global_model_, *serial.exemplar_models_],
        [threaded.global_model_, *threaded.exemplar_models_],
        strict=True,
    )
    for a, b in models:
        np.testing.assert_array_equal(a.means_, b.means_)
        np.testing.assert_array_equal(a.covars_, b.covars_)
        np.testing.assert_array_equal(a.duration_probs_, b.duration_probs_)


def _pid(shared, chunk):
    return [os.getpid()] * len(chunk)


def test_map_chunks_in_processes_runs_on_worker_processes_given_a_chunk_size():
    pids = map_chunks(_pid, list(range(8)), n_jobs=2, prefer="processes", chunk_size=1)
    assert set(pids) - {os.getpid()}


def _die_once(shared, chunk):
    """Kills the first worker process that runs an item from ``first_killer`` on (never the
    calling process), writing which item it was."""
    folder, caller, first_killer = shared
    marker = os.path.join(folder, "died")
    killers = [item for item in chunk if item >= first_killer]
    if killers and os.getpid() != caller and not os.path.exists(marker):
        with open(marker, "w") as file:
            file.write(str(killers[0]))
        os.kill(os.getpid(), signal.SIGKILL)
    # The calling process is the slow one, so the workers take most of the items.
    time.sleep((0.2 if os.getpid() == caller else 0.01) * len(chunk))
    return [(item, os.getpid()) for item in chunk]


def _always_die(caller, chunk):
    if os.getpid() != caller:
        os.kill(os.getpid(), signal.SIGKILL)
    return list(chunk)


@pytest.mark.parametrize("first_killer", [0, 6])
def test_a_worker_process_killed_mid_call_loses_and_doubles_nothing(first_killer, tmp_path):
    # From item 0: a death before any result (the calling process still waits for the
    # workers); from item 6: later, while the calling process takes chunks too (the
    # workers always hold two of the items, so one of 6..11 reaches a worker).
    items = list(range(12))
    shared = (str(tmp_path), os.getpid(), first_killer)
    results = map_chunks(_die_once, items, shared=shared, n_jobs=2, prefer="processes",
                         chunk_size=1)  # fmt: skip
    killer = int((tmp_path / "died").read_text())  # a worker did die, and the call went on
    assert [item for item, _ in results] == items
    # What killed a worker is rerun on a worker, never in the calling process.
    assert results[killer][1] != os.getpid()


def test_workers_that_keep_dying_fail_the_call_with_what_to_do():
    with pytest.raises(RuntimeError, match=r"died 3 times in one call.*n_jobs=1"):
        map_chunks(_always_die, [1, 2], shared=os.getpid(), n_jobs=2, prefer="processes",
                   chunk_size=1)  # fmt: skip


def test_map_chunks_in_processes_stays_in_this_process_for_work_too_small_to_pay():
    # A few microseconds of work: far below what starting or using workers costs.
    assert set(map_chunks(_pid, list(range(10)), n_jobs=2, prefer="processes")) == {os.getpid()}


def test_n_jobs_none_follows_joblib_parallel_config():
    joblib = pytest.importorskip("joblib")
    with joblib.parallel_config(n_jobs=2):
        assert effective_n_jobs(None) == 2
        assert effective_n_jobs(1) == 1
    assert effective_n_jobs(None) == 1


def _inner_threads(shared, chunk):
    """A chunk that itself asks for threads: they run in its own thread."""
    return [(threading.get_ident(), set(map_chunks(_thread_of, range(4), n_jobs=2))) for _ in chunk]


def _thread_of(shared, chunk):
    return [threading.get_ident()] * len(chunk)


def test_a_call_inside_a_threads_chunk_runs_serially_in_that_thread():
    results = map_chunks(_inner_threads, list(range(6)), n_jobs=2, chunk_size=1)
    assert all(inner == {outer} for outer, inner in results)


def test_the_shared_object_is_published_once_while_its_bytes_stay_the_same():
    first, again = publish({"models": [1, 2]}), publish({"models": [1, 2]})
    other = publish({"models": [3]})
    assert first.token == again.token != other.token
    assert resolve(first) is resolve(again) == {"models": [1, 2]}


SCRIPT = """
import os
import numpy as np
import parametric_hmm as ph

folder = {folder!r}
recognizer = ph.MovementRecognizer(
    {{kind: ph.load(os.path.join(folder, kind + ".phmm")) for kind in ("point", "grasp")}}
)
with np.load(os.path.join(folder, "movements.npz")) as data:
    movements = [data[f"arr_{{k}}"] for k in range(len(data.files))]
parallel = recognizer.recognize_many(movements, n_jobs=-1, chunk_size=2)
serial = recognizer.recognize_many(movements)
same = all(
    a.label == b.label and a.log_likelihoods == b.log_likelihoods
    for a, b in zip(parallel, serial, strict=True)
)
print("identical" if same else "different")
"""


@pytest.fixture(scope="module")
def script(recognizer, tmp_path_factory):
    """A user's script without a main guard, and the files it reads."""
    folder = tmp_path_factory.mktemp("script")
    for kind, model in recognizer.models.items():
        ph.save(model, folder / f"{kind}.phmm")
    np.savez(folder / "movements.npz", *_movements(6))
    path = folder / "run.py"
    path.write_text(SCRIPT.format(folder=str(folder)))
    return path


def _run(command, **options):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    done = subprocess.run(command, capture_output=True, text=True, env=env, timeout=300, **options)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_processes_work_from_a_script_without_a_main_guard(script):
    assert _run([sys.executable, str(script)]).split()[-1] == "identical"


def test_processes_work_from_a_script_read_on_standard_input(script):
    with open(script) as stdin:
        assert _run([sys.executable, "-"], stdin=stdin).split()[-1] == "identical"


def test_processes_work_in_ipython(script):
    pytest.importorskip("IPython")
    command = [sys.executable, "-m", "IPython", "--quick", "--no-banner", "-c", script.read_text()]
    assert _run(command).split()[-1] == "identical"


def test_a_small_call_with_a_shared_object_that_cannot_travel_still_runs_serially():
    lock = threading.Lock()  # cannot be pickled: the workers are not started after the call
    results = map_chunks(_tag, [1, 2, 3], shared=lock, n_jobs=2, prefer="processes")
    assert results == [(lock, item, 1) for item in (1, 2, 3)]  # the probe, then the rest
