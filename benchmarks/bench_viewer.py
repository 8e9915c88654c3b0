"""Latency of the viewer (`phmm view`): API synthesis and recognition, the page while dragging.

The paper's models (``ParametricHMM()`` defaults: 20 states, durations 4..6,
100 samples, full covariances) trained on the simulated paper protocol, point
and grasp, served by ``phmm view`` (uvicorn) in a process of its own on 127.0.0.1.

* ``GET /api/synthesize`` at random settings of the table region: the
  server-side time of each request (its ``Server-Timing`` header: parsing,
  ``synthesize(p, return_std=True)`` and JSON encoding) and the client's round
  trip, against the library call alone in the same process (the ratio is the
  API's overhead). Target: server side <= 10 ms median.
* ``POST /api/recognize`` of test movements (recognition and the 24 x 9
  likelihood surface), server side, against the same work in-process
  (``ViewerService.recognize``).
* The page while dragging, in headless Chromium (Debian's chromium and
  chromedriver, driven by Selenium): a pointer drag across the plane as
  many small moves; requestAnimationFrame callbacks per second between
  pointerdown and pointerup, and the syntheses drawn per second. Headless,
  without a GPU: a desktop browser draws at least as fast.

Run by hand (about a minute):

    .venv/bin/python benchmarks/bench_viewer.py [--settings 200] [--movements 10]
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import types
import urllib.parse
import urllib.request
import warnings
from pathlib import Path

import numpy as np

import parametric_hmm as ph
from parametric_hmm.datasets import TABLE_REGION, paper_protocol
from parametric_hmm.viewer import ViewerService
from parametric_hmm.viewer.browser import chromium_paths, headless_chromium

SYNTHESIS_TARGET_MS = 10.0

# Counts animation frames, syntheses and renders between pointerdown and pointerup.
DRAG_PROBE = """
const plane = document.querySelector('[data-testid="setting-plane"]');
const probe = {frames: 0, start: null, end: null, syntheses: 0, renders: 0};
window.dragProbe = probe;
const counters = window.phmmViewer.counters;
function count(now) {
  if (probe.start !== null && probe.end === null) probe.frames += 1;
  if (probe.end === null) requestAnimationFrame(count);
}
requestAnimationFrame(count);
plane.addEventListener("pointerdown", () => {
  probe.start = performance.now();
  probe.syntheses = counters.syntheses; probe.renders = counters.renders;
});
plane.addEventListener("pointerup", () => {
  probe.end = performance.now();
  probe.syntheses = counters.syntheses - probe.syntheses;
  probe.renders = counters.renders - probe.renders;
});
"""


@contextlib.contextmanager
def _phmm_view(models):
    """``phmm view`` of the models in a process of its own (as the browser and scripts see it).

    Yields the page's address. A client in the server's process would share
    its interpreter lock and inflate the server-side times.
    """
    with tempfile.TemporaryDirectory() as folder:
        files = [str(Path(folder) / f"{name}.phmm") for name in models]
        for model, path in zip(models.values(), files, strict=True):
            ph.save(model, path)
        command = [sys.executable, "-m", "parametric_hmm.cli", "view", *files]
        process = subprocess.Popen(
            [*command, "--port", "0", "--no-browser"], stdout=subprocess.PIPE, text=True
        )
        try:
            line = process.stdout.readline()
            if " at http://" not in line:
                raise RuntimeError(f"phmm view did not start: {line!r}")
            yield types.SimpleNamespace(url=line.split(" at ")[1].split()[0])
        finally:
            process.send_signal(signal.SIGINT)
            process.wait(60)


def _server_ms(response) -> float:
    return float(response.headers["Server-Timing"].split("dur=")[1])


def _train():
    data = paper_protocol(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ph.ConvergenceWarning)
        models = {
            k: ph.ParametricHMM().fit(data["train"].select(label=k)) for k in ("point", "grasp")
        }
    return models, data["test"]


def bench_synthesis(server, model, n_settings):
    rng = np.random.default_rng(0)
    x0, x1, y0, y1 = TABLE_REGION
    settings = np.column_stack([rng.uniform(x0, x1, n_settings), rng.uniform(y0, y1, n_settings)])
    library, server_side, round_trip = [], [], []
    for p in settings:
        start = time.perf_counter()
        model.synthesize(p, return_std=True)
        library.append(time.perf_counter() - start)
        query = urllib.parse.urlencode({"model": "point", "p": ",".join(repr(float(v)) for v in p)})
        start = time.perf_counter()
        with urllib.request.urlopen(f"{server.url}api/synthesize?{query}") as response:
            body = response.read()
            round_trip.append(time.perf_counter() - start)
            server_side.append(_server_ms(response) / 1e3)
    frames = len(json.loads(body)["frames"])
    return np.median(library), np.median(server_side), np.median(round_trip), frames, len(body)


def bench_recognition(server, service, test, n_movements):
    library, server_side = [], []
    for X in test.sequences[:n_movements]:
        payload = {"frames": X.tolist(), "rate": 60}
        start = time.perf_counter()
        service.recognize(payload)
        library.append(time.perf_counter() - start)
        request = urllib.request.Request(
            f"{server.url}api/recognize",
            json.dumps(payload).encode(),
            {"Content-Type": "application/json"},
        )
        with urllib.request.urlopen(request) as response:
            server_side.append(_server_ms(response) / 1e3)
    return np.median(library), np.median(server_side)


def bench_drag(server, n_moves):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    driver = headless_chromium()
    try:
        driver.get(server.url)
        deadline = time.monotonic() + 60
        while not driver.execute_script("return window.phmmViewer.movement !== null"):
            if time.monotonic() > deadline:
                raise RuntimeError("the page did not show a movement within 60 s")
            time.sleep(0.05)
        driver.execute_script(DRAG_PROBE)
        plane = driver.find_element(By.CSS_SELECTOR, '[data-testid="setting-plane"]')
        width = int(plane.get_attribute("width"))
        height = int(plane.get_attribute("height"))
        actions = ActionChains(driver, duration=0)
        actions.move_to_element_with_offset(plane, -width // 2 + 40, 0).click_and_hold()
        for k in range(n_moves):
            phase = 2 * np.pi * k / n_moves
            dx = round((width // 2 - 40) * np.cos(phase + np.pi))
            dy = round((height // 2 - 40) * np.sin(2 * phase))
            actions.move_to_element_with_offset(plane, dx, dy)
        actions.release().perform()
        probe = driver.execute_script("return window.dragProbe")
    finally:
        driver.quit()
    seconds = (probe["end"] - probe["start"]) / 1e3
    return probe["frames"] / seconds, probe["syntheses"] / seconds, seconds


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--settings", type=int, default=200, help="synthesis requests (200)")
    parser.add_argument("--movements", type=int, default=10, help="recognition requests (10)")
    parser.add_argument("--moves", type=int, default=300, help="pointer moves of the drag (300)")
    args = parser.parse_args(argv)
    load = os.getloadavg()
    print(f"{os.cpu_count()} CPUs, load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}")
    models, test = _train()
    with _phmm_view(models) as server:
        bench_synthesis(server, models["point"], 5)  # warm-up: numba, caches, connections
        library, server_side, round_trip, frames, size = bench_synthesis(
            server, models["point"], args.settings
        )
        print(
            f"synthesis, {args.settings} settings ({frames} frames x 21, {size / 1e3:.0f} kB JSON):"
            f" library {1e3 * library:.2f} ms, API server side {1e3 * server_side:.2f} ms "
            f"({server_side / library:.1f}x the library call), round trip {1e3 * round_trip:.2f} ms"
            f" (medians); target <= {SYNTHESIS_TARGET_MS:g} ms server side: "
            f"{'met' if 1e3 * server_side <= SYNTHESIS_TARGET_MS else 'MISSED'}"
        )
        service = ViewerService(models)
        bench_recognition(server, service, test, 1)
        library, server_side = bench_recognition(server, service, test, args.movements)
        print(
            f"recognition with likelihood surface, {args.movements} movements: library "
            f"{1e3 * library:.0f} ms, API server side {1e3 * server_side:.0f} ms "
            f"({server_side / library:.2f}x) (medians)"
        )
        if chromium_paths() is not None:
            fps, syntheses, seconds = bench_drag(server, args.moves)
            print(
                f"page while dragging (headless Chromium, {args.moves} pointer moves in "
                f"{seconds:.1f} s): {fps:.0f} animation frames/s, {syntheses:.0f} syntheses drawn/s"
            )
        else:
            print("page while dragging: skipped, chromium or chromedriver is not installed")
    load = os.getloadavg()
    print(f"load average after: {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f}")


if __name__ == "__main__":
    main()
