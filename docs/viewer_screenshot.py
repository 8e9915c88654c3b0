"""Regenerate ``docs/figures/viewer.png``: the ``phmm view`` page in one state.

The paper's models (``ParametricHMM()`` defaults) of pointing and grasping,
trained on the simulated paper protocol (seed 0), and four of its test
movements as recordings; a headless Chromium (Debian's chromium and
chromedriver) clicks a setting, recognizes one recording and is captured
while the arm holds at the target. About half a minute:

    .venv/bin/python docs/viewer_screenshot.py [--out docs/figures/viewer.png]
"""

from __future__ import annotations

import argparse
import time
import warnings

import parametric_hmm as ph
from parametric_hmm.datasets import paper_protocol
from parametric_hmm.viewer import create_app, start_server
from parametric_hmm.viewer.browser import headless_chromium


def _wait(driver, script, timeout=60.0):
    deadline = time.monotonic() + timeout
    while not driver.execute_script(script):
        if time.monotonic() > deadline:
            raise RuntimeError(f"the page did not reach: {script}")
        time.sleep(0.05)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/figures/viewer.png", help="PNG file")
    args = parser.parse_args(argv)
    data = paper_protocol(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ph.ConvergenceWarning)
        train = data["train"]
        models = {k: ph.ParametricHMM().fit(train.select(label=k)) for k in ("point", "grasp")}
    test = data["test"]
    recordings = ph.MovementSet.concat(
        test.select(label=label, parameter=setting, atol=1e-6)[:2]
        for label, setting in [("point", (5 / 12, 0.325)), ("grasp", (-7 / 60, 0.175))]
    )
    driver = headless_chromium(1180, 1000)
    try:
        with start_server(create_app(models, recordings), port=0) as server:
            driver.get(server.url)
            _wait(driver, "return window.phmmViewer.movement !== null")
            driver.execute_script(
                'document.querySelector("[data-testid=recording-select]").value = "0";'
                'document.querySelector("[data-testid=recognize]").click();'
            )
            _wait(driver, 'return document.querySelector("[data-testid=recognized-label]")')
            _wait(driver, "return window.phmmViewer.inFlight === false")
            driver.execute_script(
                'document.querySelector("[data-testid=play]").click();'
                'const s = document.querySelector("[data-testid=time-slider]");'
                "s.value = String(Math.round(0.42 * s.max));"
                's.dispatchEvent(new Event("input"));'
            )
            driver.save_screenshot(args.out)
            errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
    finally:
        driver.quit()
    if errors:
        raise RuntimeError(f"the page logged errors: {errors}")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
