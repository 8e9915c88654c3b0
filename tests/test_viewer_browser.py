"""The viewer's page in a real headless Chromium (Debian's chromium + chromium-driver, Selenium).

The server is a real uvicorn on 127.0.0.1; nothing is mocked. Skips only when
the browser or its driver is not installed (``.ci/run`` installs both).
"""

import json
import time
import urllib.parse
import urllib.request

import numpy as np
import pytest

pytest.importorskip("starlette", reason="the viewer extra is not installed")

from selenium.webdriver.common.action_chains import ActionChains
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select

import parametric_hmm as ph
from _viewer_models import table_top_models, three_setting_model
from parametric_hmm.viewer import create_app, start_server
from parametric_hmm.viewer.browser import chromium_paths, headless_chromium

pytestmark = pytest.mark.skipif(
    chromium_paths() is None,
    reason="headless Chromium is not installed: apt-get install chromium chromium-driver "
    "(.ci/run does this)",
)

PAD = 28  # the plane's margin in canvas pixels, as viewer.js draws it


def wait_until(condition, timeout=30.0, what="the page"):
    """Poll ``condition`` until it returns something truthy; bounded in time."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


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


@pytest.fixture(scope="module")
def browser():
    driver = headless_chromium()
    yield driver
    driver.quit()


@pytest.fixture
def page(browser, server):
    browser.get(server.url)
    wait_until(lambda: browser.execute_script("return window.phmmViewer.movement !== null"))
    return browser


def console_errors(driver):
    return [entry for entry in driver.get_log("browser") if entry["level"] == "SEVERE"]


def viewer_state(driver, expression):
    return driver.execute_script(
        f"return JSON.parse(JSON.stringify(window.phmmViewer.{expression}))"
    )


def api_synthesis(server, model, setting):
    p = ",".join(map(repr, setting))
    query = urllib.parse.urlencode({"model": model, "p": p})
    with urllib.request.urlopen(f"{server.url}api/synthesize?{query}", timeout=30) as response:
        return json.loads(response.read())


def canvas_pixel(driver, model, setting):
    """Offsets from the plane's centre (CSS pixels) of a setting, by the page's geometry."""
    plane = driver.find_element(By.CSS_SELECTOR, '[data-testid="setting-plane"]')
    width, height = (int(plane.get_attribute(k)) for k in ("width", "height"))
    lower, upper = np.array(model["plane"]["lower"]), np.array(model["plane"]["upper"])
    x = PAD + (setting[0] - lower[0]) / (upper[0] - lower[0]) * (width - 2 * PAD)
    y = height - PAD - (setting[1] - lower[1]) / (upper[1] - lower[1]) * (height - 2 * PAD)
    return plane, round(x - width / 2), round(y - height / 2), (upper - lower) / (width - 2 * PAD)


def shown_setting(driver):
    text = driver.find_element(By.CSS_SELECTOR, '[data-testid="current-setting"]').text
    return text, np.array([float(v) for v in text.split("(")[1].split(")")[0].split(",")])


def pause(driver):
    driver.find_element(By.CSS_SELECTOR, '[data-testid="play"]').click()
    assert viewer_state(driver, "playing") is False


def skeleton_image(driver):
    return driver.execute_script(
        'return document.querySelector("[data-testid=skeleton-view]").toDataURL()'
    )


def test_the_page_loads_without_console_errors_and_shows_the_first_model(page, models, server):
    assert console_errors(page) == []
    # Everything it loaded came from the viewer's own server (no CDN, no internet).
    loaded = page.execute_script(
        'return performance.getEntriesByType("resource").map((entry) => entry.name)'
    )
    assert any(name.endswith("/static/viewer.js") for name in loaded)
    assert all(name.startswith(server.url) for name in loaded), loaded
    assert page.title == "phmm view"
    options = Select(page.find_element(By.CSS_SELECTOR, '[data-testid="model-select"]')).options
    assert [option.text for option in options] == list(models)
    text, setting = shown_setting(page)
    settings = models["point"].exemplar_settings_
    np.testing.assert_allclose(
        setting, (settings.min(axis=0) + settings.max(axis=0)) / 2, atol=5e-4
    )
    assert text == "(0.150, 0.250)"
    recordings = Select(page.find_element(By.CSS_SELECTOR, '[data-testid="recording-select"]'))
    assert len(recordings.options) == 2


def test_a_click_on_the_plane_synthesizes_there_and_redraws_the_movement(page, server):
    pause(page)
    model = viewer_state(page, "model")
    before_image = skeleton_image(page)
    before_frames = np.array(viewer_state(page, "movement.frames"))
    target = (0.42, 0.16)
    plane, dx, dy, per_pixel = canvas_pixel(page, model, target)
    ActionChains(page).move_to_element_with_offset(plane, dx, dy).click().perform()
    wait_until(lambda: shown_setting(page)[0] != "(0.150, 0.250)", what="the setting text")
    setting = shown_setting(page)[1]
    np.testing.assert_allclose(setting, target, atol=1.5 * per_pixel.max())
    # The drawn movement is the API's synthesis at exactly the setting shown.
    movement = viewer_state(page, "movement")
    assert movement["setting"] == pytest.approx(setting, abs=5e-4)
    expected = api_synthesis(server, "point", movement["setting"])
    np.testing.assert_allclose(movement["frames"], expected["frames"], rtol=0, atol=1e-9)
    frames = np.array(movement["frames"])
    middle = np.abs(frames[len(frames) // 2] - before_frames[len(before_frames) // 2])
    assert middle.max() > 0.05  # the hand held at a target 30 cm away
    assert skeleton_image(page) != before_image
    assert console_errors(page) == []


def test_dragging_synthesizes_along_the_way_and_ends_where_released(page):
    model = viewer_state(page, "model")
    start = page.execute_script("return window.phmmViewer.counters.syntheses")
    plane, x0, y0, per_pixel = canvas_pixel(page, model, (-0.15, 0.35))
    _, x1, y1, _ = canvas_pixel(page, model, (0.45, 0.15))
    actions = ActionChains(page).move_to_element_with_offset(plane, x0, y0).click_and_hold()
    steps = 12
    for k in range(1, steps + 1):
        actions.move_to_element_with_offset(
            plane, x0 + round(k * (x1 - x0) / steps), y0 + round(k * (y1 - y0) / steps)
        )
        actions.pause(0.1)
    actions.release().perform()
    wait_until(
        lambda: np.allclose(shown_setting(page)[1], (0.45, 0.15), atol=1.5 * per_pixel.max()),
        what="the setting at the end of the drag",
    )
    synthesized = page.execute_script("return window.phmmViewer.counters.syntheses") - start
    assert synthesized >= 3  # the movement followed the drag, not just its end


def test_play_pause_and_the_time_slider_choose_the_frame_shown(page):
    frames = wait_until(lambda: viewer_state(page, "frame"), what="the animation to advance")
    assert frames > 0  # playing at the model's rate
    pause(page)
    held = viewer_state(page, "frame")
    time.sleep(0.3)
    assert viewer_state(page, "frame") == held
    page.execute_script(
        'const s = document.querySelector("[data-testid=time-slider]");'
        's.value = "30"; s.dispatchEvent(new Event("input"));'
    )
    assert viewer_state(page, "frame") == 30
    rate = viewer_state(page, "movement.rate")
    time_text = page.find_element(By.CSS_SELECTOR, '[data-testid="time-text"]').text
    assert time_text.startswith(f"{30 / rate:.2f} s")
    n_frames = len(viewer_state(page, "movement.frames"))
    assert time_text.endswith(f"frame 31/{n_frames}")


def test_a_recording_is_recognized_with_probabilities_and_its_likelihood_surface(
    page, models, recordings
):
    surface = page.find_element(By.CSS_SELECTOR, '[data-testid="likelihood-surface"]')
    assert not surface.is_displayed()  # nothing recognized yet
    Select(page.find_element(By.CSS_SELECTOR, '[data-testid="recording-select"]')).select_by_value(
        "1"
    )
    page.find_element(By.CSS_SELECTOR, '[data-testid="recognize"]').click()
    label = wait_until(
        lambda: page.find_elements(By.CSS_SELECTOR, '[data-testid="recognized-label"]'),
        what="the recognition",
    )[0].text
    expected = ph.MovementRecognizer(models).recognize(recordings.sequences[1])
    assert label == expected.label == "grasp"
    setting_text = page.find_element(By.CSS_SELECTOR, '[data-testid="recognized-setting"]').text
    assert setting_text == "(" + ", ".join(f"{v:.3f}" for v in expected.setting) + ")"
    rows = page.find_elements(By.CSS_SELECTOR, '[data-testid="probabilities"] tr')
    shown = {row.text.split()[0]: float(row.text.split()[1]) for row in rows}
    assert shown == {k: pytest.approx(v, abs=5e-4) for k, v in expected.probabilities.items()}
    # The page turned to the recognized type and synthesizes at the estimate.
    select = Select(page.find_element(By.CSS_SELECTOR, '[data-testid="model-select"]'))
    assert select.first_selected_option.text == "grasp"
    wait_until(lambda: shown_setting(page)[0] == setting_text, what="the estimate's synthesis")
    assert surface.is_displayed()
    assert console_errors(page) == []


def test_a_third_setting_coordinate_has_its_own_slider(browser):
    model = three_setting_model()
    with start_server(create_app({"reach": model}), port=0) as server3:
        browser.get(server3.url)
        wait_until(lambda: browser.execute_script("return window.phmmViewer.movement !== null"))
        slider = browser.find_element(By.CSS_SELECTOR, '[data-testid="third-slider"]')
        assert slider.is_displayed()
        plane = viewer_state(browser, "model.plane")
        browser.execute_script(
            'const s = document.querySelector("[data-testid=third-slider]");'
            's.value = "750"; s.dispatchEvent(new Event("input"));'
        )
        height = plane["lower"][2] + 0.75 * (plane["upper"][2] - plane["lower"][2])
        wait_until(
            lambda: abs(shown_setting(browser)[1][2] - height) < 1e-3, what="the third coordinate"
        )
        _, setting = shown_setting(browser)
        np.testing.assert_allclose(setting[:2], [0.2, 0.35], atol=1e-3)  # the others unchanged
        movement = viewer_state(browser, "movement")
        expected = api_synthesis(server3, "reach", movement["setting"])
        np.testing.assert_allclose(movement["frames"], expected["frames"], rtol=0, atol=1e-9)
        assert console_errors(browser) == []


def test_a_click_beyond_the_models_range_uses_the_nearest_allowed_setting(page, models):
    model = viewer_state(page, "model")
    corner = model["plane"]["upper"]  # 10 % beyond the exemplars; the grid allows 5 %
    plane, dx, dy, _ = canvas_pixel(page, model, corner)
    ActionChains(page).move_to_element_with_offset(plane, dx, dy).click().perform()
    wait_until(
        lambda: shown_setting(page)[0].endswith("(nearest allowed)"), what="the clipped setting"
    )
    allowed = models["point"].interpolation(corner, clip=True).setting
    np.testing.assert_allclose(shown_setting(page)[1], allowed, atol=5e-3)
    assert console_errors(page) == []  # the page asked with clip=1: no failed request
