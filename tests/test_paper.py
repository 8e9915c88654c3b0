"""The paper's evaluation (`phmm reproduce`): end to end, and its small pure pieces."""

import json
import math

import numpy as np
import pytest

from parametric_hmm import cli, plots
from parametric_hmm.datasets import MovementSet, table_raster
from parametric_hmm.experiments import paper

# --------------------------------------------------------------------------
# End to end
# --------------------------------------------------------------------------


def _strict_json(text):
    """Parse JSON, refusing NaN and Infinity (which json.dumps would happily write)."""

    def refuse(constant):
        raise ValueError(f"results.json holds {constant}")

    return json.loads(text, parse_constant=refuse)


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    code = cli.main(["reproduce", "--quick", "--out", str(out), "--seed", "3"])
    return code, out


@pytest.mark.slow
def test_reproduce_quick_writes_every_file(quick_run):
    code, out = quick_run
    assert code == 0
    names = ["results.json", "report.md", *paper.FIGURES.values()]
    for name in names:
        assert (out / name).is_file(), name
        assert (out / name).stat().st_size > 0, name
    for name in paper.FIGURES.values():
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name


@pytest.mark.slow
def test_reproduce_quick_json_holds_finite_numbers_for_the_whole_summary(quick_run):
    _, out = quick_run
    results = _strict_json((out / "results.json").read_text(encoding="utf-8"))
    assert results["seed"] == 3
    assert results["mode"] == "quick"
    assert results["grids"] == {"full": "3x3", "corners": "2x2"}
    summary = results["summary"]
    # every number of docs/design.md §1.6 has a row: 4 inner + 4 overall synthesis errors,
    # classification and position error for both models, four noise rows
    assert len(summary) == 16
    for row in summary:
        assert isinstance(row["ours"], float) and math.isfinite(row["ours"]), row
    # the rows are the numbers stored elsewhere in the file, not copies that could drift
    assert summary[0]["ours"] == results["synthesis"]["full"]["point"]["inner_cm"]
    by_name = {row["quantity"]: row["ours"] for row in summary}
    assert by_name["classification rate, 3x3"] == pytest.approx(
        100 * results["recognition"]["full"]["classification_rate"]
    )
    assert results["data"]["n_test"] == 70  # 35 positions x 2 types x 1 repetition
    assert [row["sigma_cm"] for row in results["noise"]] == [0.0, 5.0, 15.0]
    for name in ("full", "corners"):
        matrix = np.array(results["recognition"][name]["confusion"]["matrix"])
        assert matrix.sum() == 70
        assert results["timings"]["recognition_ms_median"][name] > 0
        for seconds in results["timings"]["train_s"][name].values():
            assert seconds > 0
    assert results["versions"]["numpy"] == np.__version__
    surface = np.array(results["loglik_surface"]["loglik"], dtype=float)
    assert surface.shape == paper.QUICK.surface_shape


@pytest.mark.slow
def test_reproduce_quick_reaches_the_papers_results(quick_run):
    """Loose anchors: a reproduction half as good as ours fails them.

    Calibrated on `phmm reproduce --quick` at seeds 0-3 (December 2026):
    classification 100 % for both models and at every noise level; 3x3
    inner synthesis error 1.6-3.5 cm per type (mean over the two types
    1.9-2.7 cm), always below the 2x2 model's (2.9-4.2 cm); position error
    0.83-0.90 cm (3x3) and 1.4-1.9 cm (2x2); 2.3-2.8 cm at 15 cm noise. The
    bounds leave room for other seeds and small changes of the method.
    """
    _, out = quick_run
    results = _strict_json((out / "results.json").read_text(encoding="utf-8"))
    for name in ("full", "corners"):
        assert results["recognition"][name]["classification_rate"] >= 0.95, name
    assert results["recognition"]["full"]["position_error_cm"] < 1.5
    assert results["recognition"]["corners"]["position_error_cm"] < 2.5
    inner = {name: results["synthesis"][name] for name in ("full", "corners")}
    assert np.mean([v["inner_cm"] for v in inner["full"].values()]) < 3.0
    for kind, values in inner["full"].items():
        assert values["inner_cm"] < inner["corners"][kind]["inner_cm"], kind
    for row in results["noise"]:
        assert row["classification_rate"] >= 0.95, row
    assert results["noise"][-1]["sigma_cm"] == 15.0
    assert results["noise"][-1]["position_error_cm"] < 4.0


@pytest.mark.slow
def test_reproduce_quick_report_embeds_every_figure(quick_run):
    _, out = quick_run
    report = (out / "report.md").read_text(encoding="utf-8")
    for name in paper.FIGURES.values():
        assert f"]({name})" in report
    assert "| quantity | paper | ours |" in report


def test_reproduce_rejects_a_data_path_that_is_not_a_folder(tmp_path, capsys):
    file = tmp_path / "movements.npz"
    file.write_bytes(b"")
    assert cli.main(["reproduce", "--data", str(file), "--out", str(tmp_path / "out")]) == 2
    assert "must be a folder holding train.npz and test.npz" in capsys.readouterr().err


# --------------------------------------------------------------------------
# Rasters
# --------------------------------------------------------------------------


def test_inner_mask_of_the_test_raster_is_its_3x5_interior():
    mask = paper.inner_mask((5, 7))
    expected = np.array([[0 < r < 4 and 0 < c < 6 for c in range(7)] for r in range(5)])
    np.testing.assert_array_equal(mask, expected)
    assert mask.sum() == 15


def test_inner_mask_needs_three_cells_per_side():
    with pytest.raises(ValueError, match="at least 3x3 cells"):
        paper.inner_mask((2, 5))


def test_raster_of_recovers_shuffled_jittered_settings():
    rng = np.random.default_rng(0)
    settings = table_raster(5, 7)
    order = rng.permutation(len(settings))
    jittered = settings[order] + rng.uniform(-1e-4, 1e-4, settings.shape)
    raster = paper.raster_of(np.repeat(jittered, 2, axis=0))
    np.testing.assert_allclose(raster.xs, np.unique(settings[:, 0]), atol=1e-4)
    np.testing.assert_allclose(raster.ys, np.unique(settings[:, 1]), atol=1e-4)
    # table_raster is row-major (rows near to far, x fastest): index = 7 * row + column
    expected = np.column_stack([order // 7, order % 7])
    np.testing.assert_array_equal(raster.cells, np.repeat(expected, 2, axis=0))


def test_raster_of_rejects_settings_that_are_not_2d():
    with pytest.raises(ValueError, match=r"settings must have shape \(K, 2\)"):
        paper.raster_of(np.zeros((4, 3)))


def test_raster_mean_averages_per_cell_and_leaves_empty_cells_nan():
    rng = np.random.default_rng(1)
    cells = rng.integers(0, 3, size=(40, 2))
    cells[cells[:, 0] == 2] = [0, 0]  # nothing lands in row 2
    raster = paper.Raster(np.array([0.0, 0.1, 0.2]), np.array([0.0, 0.1, 0.2]), cells)
    values = rng.normal(size=40)
    values[5] = np.nan
    keep = rng.random(40) < 0.7
    result = paper.raster_mean(raster, values, keep)
    for r in range(3):
        for c in range(3):
            chosen = [
                values[k]
                for k in range(40)
                if tuple(cells[k]) == (r, c) and keep[k] and np.isfinite(values[k])
            ]
            if chosen:
                assert result[r, c] == pytest.approx(np.mean(chosen))
            else:
                assert np.isnan(result[r, c])
    assert np.all(np.isnan(result[2]))


def test_synthesis_cells_takes_every_stride_th_row_and_column():
    cells = paper.synthesis_cells((5, 7), 2)
    assert {tuple(c) for c in cells} == {(r, c) for r in (0, 2, 4) for c in (0, 2, 4, 6)}
    assert len(paper.synthesis_cells((5, 7))) == 35


# --------------------------------------------------------------------------
# Subsets of the data
# --------------------------------------------------------------------------


def _movements(settings, repetitions, kinds=("point", "grasp")):
    """A MovementSet whose sequence k is constant k: order is visible in the data."""
    sequences, labels, parameters = [], [], []
    for kind in kinds:
        for p in settings:
            for _ in range(repetitions):
                sequences.append(np.full((3, 3), float(len(sequences))))
                labels.append(kind)
                parameters.append(p)
    return MovementSet(sequences, labels, np.array(parameters), 60.0)


def test_subsample_repetitions_keeps_the_first_n_of_every_type_and_setting():
    movements = _movements(table_raster(2, 2), 4)
    subset = paper.subsample_repetitions(movements, 2)
    assert len(subset) == 2 * 4 * 2
    ids = [int(X[0, 0]) for X in subset]
    assert ids == [k for k in range(32) if k % 4 < 2]
    assert paper.subsample_repetitions(movements, None) is movements
    assert len(paper.subsample_repetitions(movements, 10)) == 32


def test_corner_subset_keeps_the_four_outer_corners_of_each_type():
    settings = table_raster(3, 3)
    subset = paper.corner_subset(_movements(settings, 2))
    corners = {(x, y) for x in (-0.25, 0.55) for y in (0.10, 0.40)}
    for kind in ("point", "grasp"):
        chosen = subset.select(label=kind).settings
        assert len(chosen) == 8
        assert {tuple(np.round(p, 6)) for p in chosen} == corners


def test_load_data_reads_a_train_and_test_folder(tmp_path):
    train = _movements(table_raster(3, 3), 2)
    test = _movements(table_raster(5, 7), 1)
    train.save(tmp_path / "train.npz")
    test.save(tmp_path / "test.npz")
    data = paper.load_data(tmp_path)
    assert len(data["train"]) == len(train) and len(data["test"]) == len(test)
    np.testing.assert_array_equal(data["test"].settings, test.settings)


def test_load_data_names_the_missing_file(tmp_path):
    _movements(table_raster(3, 3), 1).save(tmp_path / "train.npz")
    with pytest.raises(FileNotFoundError, match=r"test\.npz is missing"):
        paper.load_data(tmp_path)


def test_load_data_refuses_one_type_or_1d_settings(tmp_path):
    one_type = _movements(table_raster(3, 3), 1, kinds=("point",))
    one_type.save(tmp_path / "train.npz")
    one_type.save(tmp_path / "test.npz")
    with pytest.raises(ValueError, match="at least two movement types"):
        paper.load_data(tmp_path)
    flat = MovementSet([np.zeros((3, 3))] * 2, ["point", "grasp"], np.array([0.1, 0.2]), 60.0)
    flat.save(tmp_path / "train.npz")
    with pytest.raises(ValueError, match="2-D table-top positions"):
        paper.load_data(tmp_path)


# --------------------------------------------------------------------------
# Noise and significance
# --------------------------------------------------------------------------


def test_noisy_copies_scale_one_fixed_draw_per_sequence():
    rng = np.random.default_rng(2)
    sequences = [rng.normal(size=(400, 6)), rng.normal(size=(300, 6))]
    small = paper.noisy_copies(sequences, 0.01, seed=7)
    large = paper.noisy_copies(sequences, 0.05, seed=7)
    for X, a, b in zip(sequences, small, large, strict=True):
        np.testing.assert_allclose(b - X, 5.0 * (a - X), rtol=1e-9, atol=1e-15)
        assert np.std(b - X) == pytest.approx(0.05, rel=0.05)
    other = paper.noisy_copies(sequences, 0.01, seed=8)
    assert not np.allclose(other[0], small[0])
    np.testing.assert_array_equal(paper.noisy_copies(sequences, 0.0, seed=7)[1], sequences[1])
    with pytest.raises(ValueError, match="sigma must be a standard deviation >= 0"):
        paper.noisy_copies(sequences, -0.1, seed=7)


def test_mcnemar_p_matches_the_exact_binomial_closed_form():
    a = np.array([True] * 10)
    b = a.copy()
    b[:5] = False  # five discordant pairs, all one way: p = 2 * 0.5**5
    assert paper.mcnemar_p(a, b) == pytest.approx(2 * 0.5**5)
    assert paper.mcnemar_p(a, a) == 1.0
    c = a.copy()
    c[[0, 1]] = False
    d = a.copy()
    d[[2, 3]] = False  # two discordant each way
    assert paper.mcnemar_p(c, d) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="paired results differ in shape"):
        paper.mcnemar_p(a, a[:3])


def test_wilcoxon_p_matches_the_exact_signed_rank_closed_form():
    before = np.zeros(5)
    after = np.array([0.1, 0.2, 0.3, 0.4, 0.5])  # all 5 differences positive: p = 2 / 2**5
    assert paper.wilcoxon_p(before, after) == pytest.approx(2 / 2**5)
    assert paper.wilcoxon_p(after, after) == 1.0
    with pytest.raises(ValueError, match="paired results differ in shape"):
        paper.wilcoxon_p(before, after[:3])


# --------------------------------------------------------------------------
# The summary table
# --------------------------------------------------------------------------


def _results():
    """A hand-made results dict with distinct values everywhere."""
    synthesis = {
        name: {
            kind: {"inner_cm": 1.0 + i + 0.1 * j, "all_cm": 5.0 + i + 0.1 * j}
            for j, kind in enumerate(("point", "grasp"))
        }
        for i, name in enumerate(("full", "corners"))
    }
    recognition = {
        "full": {"classification_rate": 0.9, "position_error_cm": 2.5},
        "corners": {"classification_rate": 0.8, "position_error_cm": 3.5},
    }
    columns = ("sigma_cm", "classification_rate", "mcnemar_p", "position_error_cm", "wilcoxon_p")
    noise = [
        dict(zip(columns, values, strict=True))
        for values in [
            (0.0, 0.9, 1.0, 2.5, 1.0),
            (5.0, 0.85, 0.3, 2.6, 0.2),
            (10.0, 0.88, 0.6, 3.0, 0.04),
            (15.0, 0.5, 1e-4, 9.0, 1e-6),
        ]
    ]
    return {
        "grids": {"full": "3x3", "corners": "2x2"},
        "synthesis": synthesis,
        "recognition": recognition,
        "noise": noise,
    }


def test_summary_rows_put_each_paper_number_beside_ours():
    rows = {row.quantity: row for row in paper.summary_rows(_results())}
    inner = rows["synthesis error, inner region, 3x3, grasp"]
    assert (inner.paper, inner.ours, inner.unit) == ("≈ 1.8", 1.1, "cm")
    assert rows["synthesis error, inner region, 2x2, point"].ours == 2.0
    assert rows["synthesis error, all positions, 2x2, grasp"].ours == pytest.approx(6.1)
    assert rows["classification rate, 2x2"].paper == "94"
    assert rows["classification rate, 2x2"].ours == pytest.approx(80.0)
    assert rows["classification rate, 3x3"].paper == "93"
    assert rows["position error (true type), 3x3"].ours == 2.5
    # noise: only sigma < 15 cm counts; the worst drop is at 5 cm (5 points, p = 0.3),
    # the largest error growth at 10 cm (0.5 cm, p = 0.04); the collapse at 15 cm is ignored
    noise = list(rows.values())[-4:]
    assert [row.ours for row in noise] == pytest.approx([5.0, 0.3, 0.5, 0.04])


def test_format_summary_prints_one_aligned_line_per_row():
    text = paper.format_summary(_results())
    lines = text.splitlines()
    assert len(lines) == 2 + len(paper.summary_rows(_results()))
    assert lines[0].startswith("quantity") and lines[0].rstrip().endswith("ours")
    assert len({line.index("≈ 1.8") for line in lines if "≈ 1.8" in line}) == 1
    assert "classification rate, 2x2" in text and "80 %" in text


def test_protocol_rejects_noise_levels_not_increasing_from_zero():
    with pytest.raises(ValueError, match="noise_levels must increase from 0"):
        paper.Protocol(noise_levels=(0.05, 0.1))
    with pytest.raises(ValueError, match="noise_levels must increase from 0"):
        paper.Protocol(noise_levels=(0.0, 0.1, 0.1))
    with pytest.raises(ValueError, match="test_repetitions must be None or an integer >= 1"):
        paper.Protocol(test_repetitions=0)


# --------------------------------------------------------------------------
# Figures
# --------------------------------------------------------------------------


def test_raster_maps_write_each_cell_value_and_share_one_colour_scale():
    xs, ys = np.array([0.0, 0.1, 0.2]), np.array([0.0, 0.2])
    a = np.array([[1.0, 2.0, np.nan], [3.0, 4.0, 5.0]])
    figure = plots.plot_raster_maps({"3x3": {"point": a, "grasp": 2 * a}}, xs, ys)
    axes = [ax for ax in figure.axes if ax.get_title()]
    assert [ax.get_title() for ax in axes] == ["3x3, point", "3x3, grasp"]
    texts = sorted(float(t.get_text()) for t in axes[0].texts)
    assert texts == [1.0, 2.0, 3.0, 4.0, 5.0]
    limits = {ax.collections[0].get_clim() for ax in axes}
    assert limits == {(0.0, 10.0)}


def test_raster_maps_reject_a_map_of_the_wrong_shape():
    with pytest.raises(ValueError, match=r"every map must have shape \(2, 3\)"):
        plots.plot_raster_maps({"m": {"k": np.zeros((3, 2))}}, [0, 1, 2], [0, 1])


def test_loglik_surface_marks_the_estimate_and_refuses_an_empty_surface():
    xs, ys = np.linspace(0, 0.4, 5), np.linspace(0, 0.2, 3)
    surface = -((xs[None, :] - 0.1) ** 2 + (ys[:, None] - 0.1) ** 2)
    figure = plots.plot_loglik_surface(xs, ys, surface, estimate=[0.1, 0.1], truth=[0.12, 0.1])
    marks = {line.get_label(): line.get_xydata()[0] for line in figure.axes[0].lines}
    np.testing.assert_allclose(marks["estimate"], [10.0, 10.0])
    np.testing.assert_allclose(marks["true position"], [12.0, 10.0])
    with pytest.raises(ValueError, match="no finite value"):
        plots.plot_loglik_surface(xs, ys, np.full((3, 5), np.nan))


def test_noise_curves_plot_rates_in_percent():
    figure = plots.plot_noise_curves([0, 5, 15], [1.0, 0.9, 0.5], [1.0, 2.0, 4.0])
    rate_axes = figure.axes[0]
    np.testing.assert_allclose(rate_axes.lines[0].get_ydata(), [100.0, 90.0, 50.0])
    with pytest.raises(ValueError, match="classification_rate must have the shape"):
        plots.plot_noise_curves([0, 5], [1.0], [1.0, 2.0])


def test_synthesized_vs_recorded_draws_each_point_in_cm():
    names = ["wrist", "tip"]
    synth = np.arange(12, dtype=float).reshape(2, 6) / 100.0
    figure = plots.plot_synthesized_vs_recorded([synth], [[synth, synth]], names, points=["tip"])
    lines = figure.axes[0].lines
    assert [line.get_label() for line in lines][-1] == "tip synthesized"
    np.testing.assert_allclose(lines[-1].get_data_3d()[0], synth[:, 3] * 100.0)
    with pytest.raises(ValueError, match=r"no points named \['elbow'\]"):
        plots.plot_synthesized_vs_recorded([synth], [[synth]], names, points=["elbow"])
