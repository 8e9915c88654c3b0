"""The viewer's JSON API, over HTTP against a real uvicorn server on 127.0.0.1."""

import http.client
import json
import re
import select
import signal
import subprocess
import sys
import urllib.error
import urllib.parse
import urllib.request

import numpy as np
import pytest

pytest.importorskip("starlette", reason="the viewer extra is not installed")
pytest.importorskip("uvicorn", reason="the viewer extra is not installed")

import parametric_hmm as ph
from _viewer_models import table_top_models, three_setting_model
from parametric_hmm import cli
from parametric_hmm.viewer import ViewerService, create_app, load_models, start_server


@pytest.fixture(scope="module")
def models():
    return table_top_models()[0]


@pytest.fixture(scope="module")
def recordings():
    return table_top_models()[1]


@pytest.fixture(scope="module")
def server(models, recordings):
    with start_server(create_app(models, recordings), port=0) as running:
        yield running


def request(server, path, body=None, *, method=None, headers=None):
    """(status, decoded JSON, headers) of one request; bodies given as bytes are sent as is."""
    if body is not None and not isinstance(body, bytes):
        body = json.dumps(body).encode()
    req = urllib.request.Request(
        server.url + path.lstrip("/"), data=body, method=method, headers=headers or {}
    )
    try:
        with urllib.request.urlopen(req, timeout=60) as response:
            return response.status, json.loads(response.read()), response.headers
    except urllib.error.HTTPError as error:
        return error.code, json.loads(error.read()), error.headers


def synthesize(server, model, p, **extra):
    query = urllib.parse.urlencode({"model": model, "p": ",".join(map(repr, p)), **extra})
    return request(server, f"/api/synthesize?{query}")


# --------------------------------------------------------------------------- models


def test_models_lists_each_model_with_setting_range_points_and_rate(server, models):
    status, payload, _ = request(server, "/api/models")
    assert status == 200
    assert [m["name"] for m in payload["models"]] == list(models)
    for described in payload["models"]:
        model = models[described["name"]]
        assert described["n_parameters"] == 2
        assert described["n_dims"] == model.n_dims == 21
        assert described["point_names"] == list(model.point_names_)
        assert described["rate"] == model.rate_ == 60.0
        np.testing.assert_array_equal(described["exemplar_settings"], model.exemplar_settings_)
        np.testing.assert_allclose(described["range"]["lower"], [-0.2, 0.12])
        np.testing.assert_allclose(described["range"]["upper"], [0.5, 0.38])
        lower, upper = np.array(described["plane"]["lower"]), np.array(described["plane"]["upper"])
        np.testing.assert_allclose(upper - lower, 1.2 * np.array([0.7, 0.26]))


# ------------------------------------------------------------------------ synthesis


def test_synthesis_gives_the_numbers_of_phmm_synthesize(server, models, tmp_path):
    ph.save(models["grasp"], tmp_path / "grasp.phmm")
    setting = (0.1234, 0.2718)
    out = tmp_path / "grasp.csv"
    assert (
        cli.main(["synthesize", str(tmp_path / "grasp.phmm"), "--at=0.1234,0.2718", "-o", str(out)])
        == 0
    )
    from_cli = np.loadtxt(out, delimiter=",", skiprows=1)
    status, payload, headers = synthesize(server, "grasp", setting)
    assert status == 200
    frames = np.array(payload["frames"])
    assert frames.shape == from_cli.shape
    np.testing.assert_allclose(frames, from_cli, rtol=0, atol=1e-9)
    _, std = models["grasp"].synthesize(setting, return_std=True)
    np.testing.assert_allclose(payload["std"], std, rtol=0, atol=1e-12)
    assert payload["rate"] == 60.0 and payload["setting"] == list(setting)
    assert payload["clipped"] is False
    assert headers["Server-Timing"].startswith("app;dur=")


def test_synthesis_outside_the_range_with_clip_uses_the_nearest_allowed_setting(server, models):
    status, payload, _ = synthesize(server, "point", (0.9, 0.25), clip="1")
    assert status == 200 and payload["clipped"] is True
    expected = models["point"].interpolation([0.9, 0.25], clip=True).setting
    np.testing.assert_allclose(payload["setting"], expected, rtol=0, atol=0)
    assert payload["setting"][0] < 0.9
    np.testing.assert_allclose(
        payload["frames"], models["point"].synthesize([0.9, 0.25], clip=True), rtol=0, atol=1e-12
    )


# ---------------------------------------------------------------------- recognition


def test_recognition_gives_the_recognizers_answer_and_its_likelihood_surface(
    server, models, recordings
):
    recognizer = ph.MovementRecognizer(models)
    for X, label in zip(recordings.sequences, recordings.labels, strict=True):
        status, payload, _ = request(server, "/api/recognize", {"frames": X.tolist(), "rate": 60})
        assert status == 200
        expected = recognizer.recognize(X)
        assert payload["label"] == expected.label == label
        np.testing.assert_allclose(payload["setting"], expected.setting, rtol=0, atol=1e-12)
        for kind in models:
            assert payload["probabilities"][kind] == pytest.approx(expected.probabilities[kind])
        assert payload["n_frames"] == len(X)
        assert payload["duration"] == pytest.approx(len(X) / 60)
        surface = payload["surface"]
        assert surface["model"] == label and surface["fixed"] == []
        xs, ys = (np.array(axis) for axis in surface["axes"])
        values = np.array(surface["log_likelihood"], dtype=float)  # None -> NaN
        assert values.shape == (len(xs), len(ys)) == (24, 9)
        mesh = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)
        np.testing.assert_allclose(
            values, models[label].loglik_surface(X, mesh), rtol=1e-12, equal_nan=True
        )
        # The estimate maximises the likelihood: no raster point lies above it.
        assert np.nanmax(values) <= expected.log_likelihoods[label] + 1e-6
        best = np.unravel_index(np.nanargmax(values), values.shape)
        assert np.abs(mesh[best] - expected.setting).max() < 2 * (xs[1] - xs[0])


def test_recordings_are_listed_and_served_frame_for_frame(server, recordings):
    status, payload, _ = request(server, "/api/recordings")
    assert status == 200
    listed = payload["recordings"]
    assert [r["label"] for r in listed] == list(recordings.labels)
    assert [r["n_frames"] for r in listed] == [len(X) for X in recordings.sequences]
    status, one = request(server, "/api/recordings/1")[:2]
    assert status == 200 and one["setting"] == [0.3, 0.2] and one["rate"] == 60.0
    np.testing.assert_array_equal(one["frames"], recordings.sequences[1])


# --------------------------------------------------------------------- bad requests


def _frames(n_frames=60, width=21, fill=0.1):
    return [[fill] * width for _ in range(n_frames)]


BAD_REQUESTS = [
    # (name, method, path, body, status, message pattern)
    (
        "unknown model",
        "GET",
        "/api/synthesize?model=wave&p=0.1,0.2",
        None,
        404,
        r"unknown model 'wave'; the models are 'point', 'grasp'",
    ),
    (
        "no model",
        "GET",
        "/api/synthesize?p=0.1,0.2",
        None,
        400,
        r"model is missing; add model=NAME, one of 'point', 'grasp'",
    ),
    (
        "setting not numbers",
        "GET",
        "/api/synthesize?model=point&p=left,up",
        None,
        400,
        r"p must be comma-separated numbers such as p=-0.2,0.12, got 'left,up'",
    ),
    (
        "setting missing",
        "GET",
        "/api/synthesize?model=point",
        None,
        400,
        r"p is missing; give 2 comma-separated numbers",
    ),
    (
        "setting NaN",
        "GET",
        "/api/synthesize?model=point&p=nan,0.2",
        None,
        422,
        r"p must be finite numbers, got 'nan,0.2'",
    ),
    (
        "setting of wrong length",
        "GET",
        "/api/synthesize?model=point&p=0.1,0.2,0.3",
        None,
        422,
        r"p has 3 numbers but this model needs 2",
    ),
    (
        "setting out of range",
        "GET",
        "/api/synthesize?model=point&p=2.0,0.25",
        None,
        422,
        r"outside the model's range.*pick a setting inside, or add &clip=1",
    ),
    (
        "bad clip",
        "GET",
        "/api/synthesize?model=point&p=0.1,0.2&clip=maybe",
        None,
        400,
        r"clip must be 0 or 1, got 'maybe'",
    ),
    (
        "start not numbers",
        "GET",
        "/api/synthesize?model=point&p=0.1,0.2&start=a",
        None,
        400,
        r"start must be comma-separated numbers such as x,y,z of each point in order "
        r"\(21 values, nan where free\), got 'a'",
    ),
    (
        "start of wrong length",
        "GET",
        "/api/synthesize?model=point&p=0.1,0.2&start=0.1,0.2,nan",
        None,
        422,
        r"start has 3 numbers but this model needs 21",
    ),
    (
        "malformed JSON",
        "POST",
        "/api/recognize",
        b'{"frames": [[0.1, 0.2]',
        400,
        r"the request body is not valid JSON",
    ),
    (
        "not an object",
        "POST",
        "/api/recognize",
        [[0.1] * 21],
        422,
        r'send a JSON object \{"frames"',
    ),
    (
        "frames not a list",
        "POST",
        "/api/recognize",
        {"frames": "all of them"},
        422,
        r'"frames" must be a list of frames, each a list of 21 numbers, got str',
    ),
    (
        "wrong frame width",
        "POST",
        "/api/recognize",
        {"frames": _frames(width=20)},
        422,
        r"frame 0 has 20 values; every frame needs 21 numbers",
    ),
    (
        "ragged frames",
        "POST",
        "/api/recognize",
        {"frames": _frames()[:5] + [[0.1] * 22] + _frames()},
        422,
        r"frame 5 has 22 values",
    ),
    (
        "NaN in frames",
        "POST",
        "/api/recognize",
        b'{"frames": ['
        + b",".join([b"[" + b",".join([b"0.1"] * 20 + [b"NaN"]) + b"]"] * 60)
        + b"]}",
        422,
        r"NaN is not a JSON number; send finite numbers only",
    ),
    (
        "null in frames",
        "POST",
        "/api/recognize",
        {"frames": _frames()[:3] + [[0.1] * 4 + [None] + [0.1] * 16] + _frames()},
        422,
        r"frame 3, column 4 is null, not a number",
    ),
    (
        "string in frames",
        "POST",
        "/api/recognize",
        {"frames": [["0.1"] * 21] * 60},
        422,
        r'frame 0, column 0 is "0.1", not a number',
    ),
    (
        "too few frames",
        "POST",
        "/api/recognize",
        {"frames": _frames(n_frames=9)},
        422,
        r"the movement has 9 frames, too few to recognize: send at least 10",
    ),
    ("no frames", "POST", "/api/recognize", {"frames": []}, 422, r"has 0 frames, too few"),
    (
        "bad rate",
        "POST",
        "/api/recognize",
        {"frames": _frames(), "rate": -60},
        422,
        r'"rate" must be a positive number of frames per second, got -60',
    ),
    (
        "oversized body",
        "POST",
        "/api/recognize",
        b" " * (16 * 2**20 + 1),
        413,
        r"the request body is larger than 16777216 bytes",
    ),
    ("unknown recording", "GET", "/api/recordings/7", None, 404, r"no recording '7': 0 to 1"),
    (
        "unknown route",
        "GET",
        "/api/simulate",
        None,
        404,
        r"no such page or API route: /api/simulate; the API is GET /api/models",
    ),
    ("wrong method", "GET", "/api/recognize", None, 405, r"GET is not allowed on /api/recognize"),
]


@pytest.mark.parametrize(
    "method, path, body, status, pattern",
    [case[1:] for case in BAD_REQUESTS],
    ids=[case[0] for case in BAD_REQUESTS],
)
def test_every_bad_request_is_refused_with_a_message_and_the_server_keeps_serving(
    server, method, path, body, status, pattern
):
    headers = {"Content-Type": "application/json"} if body is not None else {}
    got, payload, response_headers = request(server, path, body, method=method, headers=headers)
    assert got == status
    assert response_headers["Content-Type"] == "application/json"
    assert list(payload) == ["error"]
    assert "Traceback" not in payload["error"] and 'File "' not in payload["error"]

    assert re.search(pattern, payload["error"]), payload["error"]
    assert synthesize(server, "point", (0.1, 0.25))[0] == 200  # still serving


def test_a_body_sent_in_chunks_is_refused_once_it_exceeds_the_limit(models):
    with start_server(create_app(models, max_body_bytes=1000), port=0) as small:
        host, port = urllib.parse.urlsplit(small.url).netloc.split(":")
        connection = http.client.HTTPConnection(host, int(port), timeout=30)
        chunks = (
            json.dumps({"frames": _frames()}).encode()[k : k + 500] for k in range(0, 20000, 500)
        )
        connection.request("POST", "/api/recognize", body=chunks, encode_chunked=True)
        response = connection.getresponse()
        assert response.status == 413
        assert "larger than 1000 bytes" in json.loads(response.read())["error"]
        connection.close()
        status, payload, _ = request(small, "/api/recognize", {"frames": _frames(n_frames=3)})
        assert status == 422 and "too few" in payload["error"]


def test_start_and_goal_make_the_synthesis_pass_through_given_frames(server, models):
    model = models["point"]
    free = model.synthesize([0.1, 0.25])
    start, goal = free[0] + 0.01, free[-1] - 0.01
    start[3:] = np.nan  # only the sternum's position is given
    status, payload, _ = synthesize(
        server,
        "point",
        (0.1, 0.25),
        start=",".join(repr(float(v)) for v in start),
        goal=",".join(repr(float(v)) for v in goal),
    )
    assert status == 200
    expected, std = model.synthesize([0.1, 0.25], start=start, goal=goal, return_std=True)
    np.testing.assert_allclose(payload["frames"], expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(payload["std"], std, rtol=0, atol=1e-12)
    np.testing.assert_allclose(payload["frames"][0][:3], start[:3], rtol=0, atol=1e-9)
    np.testing.assert_allclose(payload["frames"][-1], goal, rtol=0, atol=1e-9)
    status, payload, _ = synthesize(server, "point", (0.1, 0.25), goal="inf," * 20 + "0")
    assert status == 422
    assert payload["error"].startswith("goal must be finite numbers or nan where free")


# ------------------------------------------------------------------- start-up errors


def test_model_files_are_named_by_their_stem(models, tmp_path):
    for name, model in models.items():
        ph.save(model, tmp_path / f"{name}.phmm")
    loaded = load_models([tmp_path / "grasp.phmm", tmp_path / "point.phmm"])
    assert list(loaded) == ["grasp", "point"]
    np.testing.assert_array_equal(
        loaded["point"].synthesize([0.1, 0.2]), models["point"].synthesize([0.1, 0.2])
    )
    (tmp_path / "other").mkdir()
    ph.save(models["point"], tmp_path / "other" / "grasp.phmm")
    with pytest.raises(ValueError, match="two model files are named 'grasp'"):
        load_models([tmp_path / "grasp.phmm", tmp_path / "other" / "grasp.phmm"])
    with pytest.raises(ValueError, match="give at least one model file"):
        load_models([])


def test_the_viewer_refuses_plain_hmms_and_recordings_of_other_points(models, recordings):
    with pytest.raises(TypeError, match="the viewer needs a ParametricHMM"):
        ViewerService({"point": models["point"].model_at([0.1, 0.2])})
    narrow = ph.MovementSet(
        [X[:, :18] for X in recordings], recordings.labels, recordings.settings, rate=60.0
    )
    with pytest.raises(
        ValueError, match="the recordings have 18 columns per frame but the models 21"
    ):
        ViewerService(models, narrow)


# ------------------------------------------------------------------------- phmm view


def test_phmm_view_serves_model_files_and_recordings_until_interrupted(
    models, recordings, tmp_path
):
    for name, model in models.items():
        ph.save(model, tmp_path / f"{name}.phmm")
    recordings.save(tmp_path / "recordings.npz")
    command = [sys.executable, "-m", "parametric_hmm.cli", "view", str(tmp_path / "point.phmm")]
    command += [str(tmp_path / "grasp.phmm"), "--data", str(tmp_path / "recordings.npz")]
    command += ["--port", "0", "--no-browser"]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        ready, _, _ = select.select([process.stdout], [], [], 120)
        assert ready, "phmm view printed no address within 120 s"
        line = process.stdout.readline()
        match = re.fullmatch(
            r"phmm view: point, grasp at (http://127\.0\.0\.1:\d+/)  \(Ctrl-C stops\)\n", line
        )
        assert match, line
        with urllib.request.urlopen(match[1] + "api/recordings", timeout=30) as response:
            listed = json.loads(response.read())["recordings"]
        assert [r["label"] for r in listed] == ["point", "grasp"]
        with urllib.request.urlopen(match[1], timeout=30) as response:
            assert b'data-testid="setting-plane"' in response.read()
    finally:
        process.send_signal(signal.SIGINT)
        _, stderr = process.communicate(timeout=60)
    assert process.returncode == 0, stderr


def test_phmm_view_reports_a_missing_model_file(tmp_path, capsys):
    assert cli.main(["view", str(tmp_path / "nothing.phmm"), "--no-browser"]) == 2
    assert "nothing.phmm" in capsys.readouterr().err


# -------------------------------------------------------------- three setting coordinates


def test_a_model_of_three_setting_coordinates_is_synthesized_and_recognized_in_slices():
    model = three_setting_model()
    with start_server(create_app({"reach": model}), port=0) as server3:
        described = request(server3, "/api/models")[1]["models"][0]
        assert described["n_parameters"] == 3 and described["point_names"] == []
        status, payload, _ = synthesize(server3, "reach", (0.1, 0.3, 0.25))
        assert status == 200
        np.testing.assert_allclose(
            payload["frames"], model.synthesize([0.1, 0.3, 0.25]), rtol=0, atol=1e-9
        )
        X = model.synthesize([0.3, 0.25, 0.15])
        status, result, _ = request(server3, "/api/recognize", {"frames": X.tolist()})
        assert status == 200 and result["label"] == "reach" and result["duration"] is None
        estimate = ph.MovementRecognizer({"reach": model}).recognize(X).setting
        np.testing.assert_allclose(result["setting"], estimate, rtol=0, atol=1e-12)
        surface = result["surface"]
        np.testing.assert_allclose(surface["fixed"], estimate[2:], rtol=0, atol=1e-12)
        xs, ys = (np.array(axis) for axis in surface["axes"])
        mesh = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1)
        cut = np.concatenate([mesh, np.full((*mesh.shape[:2], 1), estimate[2])], axis=-1)
        np.testing.assert_allclose(
            np.array(surface["log_likelihood"], dtype=float),
            model.loglik_surface(X, cut),
            rtol=1e-12,
            equal_nan=True,
        )


def test_an_unexpected_failure_answers_500_without_a_traceback_and_the_server_goes_on(models):
    class Failing(ph.ParametricHMM):
        """A model whose synthesis breaks in a way the viewer does not expect."""

        def synthesize(self, p, **kwargs):
            raise RuntimeError("secret internal detail")

    failing = Failing(n_states=10, n_samples=50)
    failing.__dict__.update(models["point"].__dict__)
    with start_server(create_app({"point": models["point"], "bad": failing}), port=0) as both:
        status, payload, _ = synthesize(both, "bad", (0.1, 0.25))
        assert status == 500
        assert payload["error"].startswith("internal error (RuntimeError) while answering")
        assert "secret" not in payload["error"] and "Traceback" not in payload["error"]
        assert synthesize(both, "point", (0.1, 0.25))[0] == 200
