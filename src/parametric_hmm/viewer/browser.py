"""A headless Chromium driven by Selenium, for the viewer's tests, benchmark and screenshots.

Uses the system's browser and driver (Debian: ``apt-get install chromium
chromium-driver``); nothing is downloaded.
"""

from __future__ import annotations

import shutil

__all__ = ["chromium_paths", "headless_chromium"]


def chromium_paths() -> tuple[str, str] | None:
    """``(chromium, chromedriver)`` found on the PATH, or None when either is missing."""
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    return (browser, driver) if browser and driver else None


def headless_chromium(width: int = 1400, height: int = 1000):
    """A Selenium WebDriver on a headless Chromium window of ``width`` x ``height`` CSS pixels.

    The browser's console is recorded (``driver.get_log("browser")``). Quit it
    with ``driver.quit()``.

    Raises
    ------
    FileNotFoundError
        If chromium or chromedriver is not installed.
    ImportError
        If selenium is not installed (it comes with the ``test`` extra).
    """
    paths = chromium_paths()
    if paths is None:
        raise FileNotFoundError(
            "chromium and chromedriver are needed: apt-get install chromium chromium-driver."
        )
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError as error:
        raise ImportError('selenium is needed: pip install "parametric-hmm[test]".') from error
    options = webdriver.ChromeOptions()
    options.binary_location = paths[0]
    # --no-sandbox: CI runs as root, where Chromium's sandbox refuses to start.
    for argument in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"):
        options.add_argument(argument)
    options.add_argument(f"--window-size={width},{height}")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(options=options, service=Service(paths[1]))
    driver.set_page_load_timeout(60)
    driver.set_script_timeout(60)
    return driver
