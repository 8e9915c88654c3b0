"""The built manual in a real headless Chromium: the front page, the API page of
ParametricHMM and a gallery example with its figure open without console errors or
broken internal links.

The pages come from ``make docs`` (``docs/_build/html``); without a build the tests skip
and say so. ``.ci/run`` runs them after ``make docs``.
"""

import functools
import http.server
import importlib.util
import threading
import time
import urllib.parse
from pathlib import Path

import pytest

pytest.importorskip("selenium", reason="selenium (the test extra) is not installed")

ROOT = Path(__file__).resolve().parents[1]
HTML = ROOT / "docs" / "_build" / "html"

# The viewer's Chromium helper, read as a file: the viewer package itself needs its extra.
_spec = importlib.util.spec_from_file_location(
    "_phmm_browser", ROOT / "src" / "parametric_hmm" / "viewer" / "browser.py"
)
_browser = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_browser)
chromium_paths, headless_chromium = _browser.chromium_paths, _browser.headless_chromium
PAGES = [
    "index.html",
    "api/generated/parametric_hmm.ParametricHMM.html",
    "auto_examples/plot_synthesize_new_setting.html",
]

pytestmark = [
    pytest.mark.skipif(
        not (HTML / "index.html").exists(),
        reason="the manual is not built: run `make docs` first (.ci/run does)",
    ),
    pytest.mark.skipif(
        chromium_paths() is None,
        reason="headless Chromium is not installed: apt-get install chromium chromium-driver "
        "(.ci/run does this)",
    ),
]


class _QuietHandler(http.server.SimpleHTTPRequestHandler):
    def log_message(self, format, *args):
        pass


@pytest.fixture(scope="module")
def site():
    handler = functools.partial(_QuietHandler, directory=str(HTML))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}/"
    server.shutdown()
    server.server_close()
    thread.join()


@pytest.fixture(scope="module")
def browser():
    driver = headless_chromium()
    yield driver
    driver.quit()


def open_page(browser, url):
    browser.get(url)
    deadline = time.monotonic() + 30
    while browser.execute_script("return document.readyState") != "complete":
        assert time.monotonic() < deadline, f"{url} did not finish loading"
        time.sleep(0.05)


def internal_targets(browser, site):
    """``(href, path, fragment)`` of every link on the page that stays on the site."""
    hrefs = browser.execute_script(
        "return Array.from(document.querySelectorAll('a[href]'), a => a.href)"
    )
    targets = []
    for href in hrefs:
        if not href.startswith(site):
            continue
        parsed = urllib.parse.urlparse(href)
        path = urllib.parse.unquote(parsed.path.lstrip("/")) or "index.html"
        if path.endswith("/"):
            path += "index.html"
        targets.append((href, path, parsed.fragment))
    return targets


@pytest.mark.parametrize("page", PAGES)
def test_page_opens_without_console_errors_or_broken_links(browser, site, page):
    open_page(browser, site + page)
    errors = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert errors == [], errors
    assert browser.title, "the page has no title"
    broken = []
    for href, path, fragment in internal_targets(browser, site):
        target = HTML / path
        if not target.is_file():
            broken.append(href)
        elif fragment and f'id="{fragment}"' not in target.read_text(errors="replace"):
            broken.append(href)
    assert broken == [], f"{page}: broken internal links {broken[:5]}"
    images = browser.execute_script(
        "return Array.from(document.images, i => [i.src, i.complete && i.naturalWidth > 0])"
    )
    assert all(ok for _, ok in images), [src for src, ok in images if not ok]


def test_api_page_documents_the_class(browser, site):
    open_page(browser, site + PAGES[1])
    text = browser.find_element("tag name", "main").text
    for expected in ("ParametricHMM", "Parameters", "synthesize", "estimate"):
        assert expected in text


def test_gallery_example_shows_its_figure(browser, site):
    open_page(browser, site + PAGES[2])
    figures = browser.execute_script(
        "return Array.from(document.querySelectorAll('img.sphx-glr-single-img'),"
        " i => i.naturalWidth)"
    )
    assert figures and all(width > 100 for width in figures), figures
