"""Old module paths of the flat layout: importable, warning, and resolving to the new objects."""

import importlib
import subprocess
import sys

import pytest

import parametric_hmm as ph
from parametric_hmm._aliases import ALIASES

# Each old path with names it exported, and where each now lives.
OLD_NAMES = {
    "arrays": {"check_frames": "_validation", "group_settings": "preprocessing.settings"},
    "grid": {"RectilinearGrid": "layouts.grid", "make_layout": "layouts.choice"},
    "parallel": {"map_chunks": "execution.local"},
    "persistence": {"load": "io.model_files", "save": "io.model_files"},
    "pointing": {"PointingRecognizer": "experiments.pointing.pipeline"},
    "streaming": {"StreamingRecognizer": "recognition.streaming"},
    "datasets.preprocessing": {"resample": "preprocessing.resampling"},
    "datasets.gaps": {"fill_gaps": "preprocessing.gaps"},
}


@pytest.mark.parametrize("old", sorted(OLD_NAMES))
def test_an_old_path_warns_and_gives_the_objects_of_the_new_one(old):
    with pytest.warns(DeprecationWarning, match=rf"parametric_hmm\.{old} is deprecated"):
        module = importlib.import_module(f"parametric_hmm.{old}")
    for name, home in OLD_NAMES[old].items():
        assert getattr(module, name) is getattr(
            importlib.import_module(f"parametric_hmm.{home}"), name
        )


def test_every_alias_points_at_modules_that_exist():
    for targets in ALIASES.values():
        for target in targets:
            importlib.import_module(f"parametric_hmm.{target}")


def test_an_old_path_as_an_attribute_of_the_package_works_too():
    with pytest.warns(DeprecationWarning, match="parametric_hmm.blending is deprecated"):
        blending = ph.blending
    assert (
        blending.blend_means
        is importlib.import_module("parametric_hmm.parametric.blending").blend_means
    )


def test_a_name_the_old_module_never_had_is_an_attribute_error():
    with pytest.warns(DeprecationWarning):
        module = importlib.import_module("parametric_hmm.scattered")
    with pytest.raises(AttributeError, match="has no attribute 'no_such_name'"):
        module.no_such_name  # noqa: B018
    with pytest.raises(AttributeError, match="has no attribute 'no_such_module'"):
        ph.no_such_module  # noqa: B018


def test_from_old_import_works_in_a_fresh_interpreter():
    code = (
        "import warnings; warnings.simplefilter('error')\n"
        "try:\n"
        "    from parametric_hmm.grid import RectilinearGrid\n"
        "except DeprecationWarning as w:\n"
        "    print('warned:', w)\n"
        "warnings.simplefilter('ignore')\n"
        "from parametric_hmm.grid import RectilinearGrid\n"
        "from parametric_hmm.layouts import RectilinearGrid as New\n"
        "assert RectilinearGrid is New\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert (
        "warned: parametric_hmm.grid is deprecated: import from parametric_hmm.layouts"
        in out.stdout
    )


def test_renamed_result_fields_keep_their_old_names_with_a_warning(toy_point_model):
    from conftest import reach

    X = reach([0.4, 0.3])
    estimate = toy_point_model.estimate(X)
    with pytest.warns(DeprecationWarning, match="parameter is deprecated: use setting"):
        assert estimate.parameter is estimate.setting
    recognition = ph.MovementRecognizer({"point": toy_point_model}).recognize(X)
    with pytest.warns(DeprecationWarning, match="parameters is deprecated: use settings"):
        assert recognition.parameters is recognition.settings
    with pytest.warns(DeprecationWarning, match="parameter is deprecated: use setting"):
        assert recognition.parameter is recognition.setting
    with pytest.warns(DeprecationWarning, match="ParameterEstimate is deprecated"):
        assert ph.ParameterEstimate is ph.SettingEstimate


def test_a_movement_set_takes_and_gives_its_settings_under_the_old_name_too():
    import numpy as np

    sequences, settings = [np.zeros((3, 3)), np.ones((4, 3))], [[0.1], [0.2]]
    with pytest.warns(DeprecationWarning, match=r"MovementSet\(parameters=...\) is deprecated"):
        old = ph.MovementSet(sequences, ["a", "b"], parameters=settings, rate=60.0)
    new = ph.MovementSet(sequences, ["a", "b"], settings, 60.0)
    np.testing.assert_array_equal(old.settings, new.settings)
    with pytest.warns(DeprecationWarning, match="parameters is deprecated: use settings"):
        np.testing.assert_array_equal(old.parameters, new.settings)
    with pytest.warns(DeprecationWarning, match=r"select\(parameter=...\) is deprecated"):
        assert len(new.select(parameter=[0.2])) == 1
    with pytest.raises(TypeError, match="needs the settings and the rate"):
        ph.MovementSet(sequences, ["a", "b"], settings)


def test_a_loader_takes_the_old_keyword_for_the_setting(tmp_path):
    import numpy as np

    from parametric_hmm.datasets import load_numpy

    np.save(tmp_path / "one.npy", np.zeros((5, 3)))
    with pytest.warns(DeprecationWarning, match=r"load_numpy\(parameter=...\) is deprecated"):
        old = load_numpy(tmp_path / "one.npy", rate=60.0, parameter=[0.3])
    new = load_numpy(tmp_path / "one.npy", rate=60.0, setting=[0.3])
    np.testing.assert_array_equal(old.settings, new.settings)
    with pytest.raises(TypeError, match="got both setting= and its old name parameter="):
        load_numpy(tmp_path / "one.npy", rate=60.0, setting=[0.3], parameter=[0.3])
