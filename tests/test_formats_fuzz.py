"""Fuzzing the loaders: corrupted files raise ValueError (FormatError) or load, never anything else.

Each text format starts from a small valid file in its real layout, which
hypothesis then damages (lines dropped, doubled or swapped, characters
replaced, text inserted, the file cut), plus arbitrary text; text without a
single number is always refused. A C3D file gets
its bytes flipped and is cut, each read in a forked child so that a crash of
the C library would show as a failure instead of killing the run. The
example counts are bounded to keep the suite fast in CI.
"""

import os
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from _formats import (
    ARM_BVH,
    movement,
    write_motion_analysis_trc,
    write_qualisys_tsv,
    write_vicon_csv,
)
from parametric_hmm.datasets import (
    MovementSet,
    load_bvh,
    load_c3d,
    load_csv,
    load_movements,
    load_qualisys_tsv,
    load_trc,
    load_vicon_csv,
    save_c3d,
)

ALPHABET = st.sampled_from(
    list("0123456789.,-+e\t :{}XYZ\nabcNaN") + ["", "Frame", "MOTION", "End"]
)
FUZZ = settings(
    max_examples=60,
    deadline=None,
    derandomize=True,  # the same examples in every CI run
    suppress_health_check=[HealthCheck.too_slow],
)


def seeds(directory):
    """A small valid file of each text format, with its loader: {name: (text, loader)}."""
    X = movement()[:8, :6]  # two markers, eight frames
    labels = ["RFIN", "RWRA"]
    write_vicon_csv(directory / "v.csv", X, labels, devices=False)
    write_qualisys_tsv(directory / "q.tsv", X, labels, events=[("Start", 2)])
    write_motion_analysis_trc(directory / "t.trc", X, labels)
    (directory / "b.bvh").write_text(
        ARM_BVH + "Frames: 2\nFrame Time: 0.01\n" + ("1 90 3 " + "10 " * 18 + "\n") * 2
    )
    (directory / "c.csv").write_text(
        "time,a_x,a_y,a_z,b_x,b_y,b_z\n"
        + "".join(f"{k / 60},{0.1 * k},0.2,0.3,0.5,0.1,{0.01 * k}\n" for k in range(6))
    )
    loaders = {
        "v.csv": load_vicon_csv,
        "q.tsv": load_qualisys_tsv,
        "t.trc": load_trc,
        "b.bvh": load_bvh,
        "c.csv": load_csv,
    }
    return {name: ((directory / name).read_text(), loader) for name, loader in loaders.items()}


@pytest.fixture(scope="module")
def valid_files(tmp_path_factory):
    return seeds(tmp_path_factory.mktemp("seeds"))


@st.composite
def damaged(draw, text):
    """The text after one to four random edits."""
    lines = text.split("\n")
    for _ in range(draw(st.integers(1, 4))):
        k = draw(st.integers(0, max(len(lines) - 1, 0)))
        edit = draw(st.sampled_from(["drop", "double", "swap", "replace", "insert", "cut"]))
        if not lines:
            lines = [""]
        if edit == "drop":
            del lines[k]
        elif edit == "double":
            lines.insert(k, lines[k])
        elif edit == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[k], lines[j] = lines[j], lines[k]
        elif edit in ("replace", "insert"):
            line = lines[k]
            at = draw(st.integers(0, len(line)))
            new = "".join(draw(st.lists(ALPHABET, max_size=4)))
            width = draw(st.integers(0, 3)) if edit == "replace" else 0
            lines[k] = line[:at] + new + line[at + width :]
        else:
            lines = lines[: k + 1]
            lines[-1] = lines[-1][: draw(st.integers(0, len(lines[-1])))]
    return "\n".join(lines)


def load_or_refuse(path, loader):
    """Loading either works or raises ValueError; anything else fails the test."""
    try:
        result = loader(path)
    except ValueError:
        return None
    assert isinstance(result, MovementSet)
    return result


@pytest.mark.parametrize("name", ["v.csv", "q.tsv", "t.trc", "b.bvh", "c.csv"])
@FUZZ
@given(data=st.data())
def test_damaged_text_files_load_or_raise_value_error(valid_files, tmp_path_factory, name, data):
    text, loader = valid_files[name]
    path = tmp_path_factory.getbasetemp() / f"fuzz-{name}"
    path.write_text(data.draw(damaged(text)), encoding="utf-8")
    load_or_refuse(path, loader)
    load_or_refuse(path, load_movements)


LOADERS = (load_movements, load_vicon_csv, load_qualisys_tsv, load_trc, load_bvh)
SUFFIXES = st.sampled_from([".csv", ".tsv", ".trc", ".bvh", ".txt"])


def spells_no_nan_or_infinity(text):
    """True unless ``text`` contains "nan" or "inf" in any case (numbers without digits)."""
    lowered = text.lower()
    return "nan" not in lowered and "inf" not in lowered


# Text without a single number: never a movement, whatever its layout (no digit
# of any script, and no NaN or infinity), with the formats' keywords mixed in.
NUMBERLESS = (
    st.lists(
        st.one_of(
            st.characters(exclude_categories=("N", "Cs")),
            st.sampled_from(["Frame", "Frames:", "MOTION", "HIERARCHY", "ROOT", "End", "time"]),
        ),
        max_size=100,
    )
    .map("".join)
    .filter(spells_no_nan_or_infinity)
)


def write_text(path, text):
    path.write_bytes(text.encode("utf-8", "surrogatepass"))
    return path


@FUZZ
@given(text=st.text(max_size=300), suffix=SUFFIXES)
def test_arbitrary_text_loads_or_is_refused_with_value_error(tmp_path_factory, text, suffix):
    path = write_text(tmp_path_factory.getbasetemp() / f"arbitrary{suffix}", text)
    for loader in LOADERS:
        load_or_refuse(path, loader)


@FUZZ
@given(text=NUMBERLESS, suffix=SUFFIXES)
def test_text_without_a_number_is_refused_with_value_error(tmp_path_factory, text, suffix):
    path = write_text(tmp_path_factory.getbasetemp() / f"numberless{suffix}", text)
    for loader in LOADERS:
        with pytest.raises(ValueError):
            loader(path)


def test_the_valid_seeds_load(valid_files, tmp_path_factory):
    for name, (text, loader) in valid_files.items():
        path = tmp_path_factory.getbasetemp() / f"seed-{name}"
        path.write_text(text)
        assert load_or_refuse(path, loader) is not None, name


@pytest.mark.skipif(sys.platform == "win32", reason="needs os.fork")
def test_corrupted_c3d_files_raise_value_error_without_crashing(tmp_path):
    pytest.importorskip("ezc3d")
    X = np.random.default_rng(0).uniform(-1.0, 1.0, (20, 6))
    base = save_c3d(tmp_path / "base.c3d", X, ["a", "b"], 60.0, events=[("General", "S", 0.1)])
    original = base.read_bytes()
    rng = np.random.default_rng(1)
    failures = []
    for trial in range(80):
        damaged_bytes = bytearray(original)
        if trial % 5 == 0:
            damaged_bytes = damaged_bytes[: rng.integers(len(original))]
        else:  # the header and parameter section, where sizes and counts live
            for at in rng.integers(0, 1400, rng.integers(1, 4)):
                damaged_bytes[at] = rng.integers(256)
        path = tmp_path / "damaged.c3d"
        path.write_bytes(damaged_bytes)
        pid = os.fork()
        if pid == 0:  # the child reads; it exits 0 on success or ValueError, 1 otherwise
            try:
                load_c3d(path, events="S")
            except ValueError:
                pass
            except BaseException:
                os._exit(1)
            os._exit(0)
        _, status = os.waitpid(pid, 0)
        if status != 0:
            failures.append((trial, status))
    assert failures == []
