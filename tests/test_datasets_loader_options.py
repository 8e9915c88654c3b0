"""The loaders' shared options: one description each, checked once."""

import inspect

import pytest

from parametric_hmm.datasets import (
    load_bvh,
    load_c3d,
    load_csv,
    load_numpy,
    load_openpose,
    load_qualisys_tsv,
    load_reach_to_grasp,
    load_trc,
    load_vicon_csv,
    load_vr_pointing,
)
from parametric_hmm.datasets._loader_options import OPTION_DOCS, TrialOptions, shared_options

LOADERS = [
    load_bvh,
    load_c3d,
    load_csv,
    load_numpy,
    load_openpose,
    load_qualisys_tsv,
    load_reach_to_grasp,
    load_trc,
    load_vicon_csv,
    load_vr_pointing,
]


@pytest.mark.parametrize("loader", LOADERS, ids=lambda f: f.__name__)
def test_every_shared_option_of_a_loader_is_documented_once_with_its_default(loader):
    doc = loader.__doc__
    assert "{shared_options}" not in doc
    for name, parameter in inspect.signature(loader).parameters.items():
        if name in OPTION_DOCS:
            entries = [line for line in doc.split("\n") if line.strip().startswith(f"{name} :")]
            assert len(entries) == 1, name
            if parameter.default is not None:
                shown = (
                    f'"{parameter.default}"'
                    if isinstance(parameter.default, str)
                    else repr(parameter.default)
                )
                assert f"default {shown}" in entries[0]


def test_the_decorator_fills_the_marker_with_the_signature_defaults():
    @shared_options("max_gap", "subject")
    def loader(path, *, max_gap=0.5, subject="Anna"):
        """Load.

        Parameters
        ----------
        path : str
        {shared_options}
        """

    assert "    max_gap : float, default 0.5\n" in loader.__doc__
    assert '    subject : str, default "Anna"\n' in loader.__doc__


def test_the_decorator_refuses_unknown_or_absent_options_and_a_missing_marker():
    with pytest.raises(ValueError, match="no shared option"):
        shared_options("colour")
    with pytest.raises(ValueError, match="has no parameter"):
        shared_options("max_gap")(lambda path: None)

    def undocumented(path, *, max_gap=0.2):
        """No marker."""

    with pytest.raises(ValueError, match="shared_options"):
        shared_options("max_gap")(undocumented)


@pytest.mark.parametrize(
    ("options", "error", "message"),
    [
        ({"label": 3}, TypeError, "label"),
        ({"max_gap": -0.1}, ValueError, "max_gap"),
        ({"max_gap": "0.2"}, TypeError, "max_gap"),
        ({"zero_is_gap": "yes"}, TypeError, "zero_is_gap"),
        ({"subject": 7}, TypeError, "subject"),
    ],
)
def test_trial_options_name_the_bad_option(options, error, message):
    with pytest.raises(error, match=message):
        TrialOptions(**options)


def test_a_loader_refuses_a_bad_shared_option(tmp_path):
    path = tmp_path / "walk.csv"
    path.write_text("time,a_x,a_y,a_z\n0,0,0,1\n0.1,0,0,1\n")
    with pytest.raises(ValueError, match="max_gap"):
        load_csv(path, max_gap=-1.0)
