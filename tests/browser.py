"""Headless Chromium driven by Selenium, for the tests and benchmarks of report/index.html.

Debian's ``chromium`` and ``chromium-driver`` packages (``.ci/run`` installs them when missing);
nothing is ever downloaded: the driver and browser are given by path, never fetched by Selenium Manager.
"""

from __future__ import annotations

import shutil
import time

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")


def why_no_chromium() -> str | None:
    """None when a page can be opened, else the reason (for pytest.skip)."""
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install -e '.[dev]')"
    if not any(shutil.which(name) for name in CHROMIUM_NAMES):
        return "no Chromium on this machine (apt-get install chromium chromium-driver, as .ci/run does)"
    if not shutil.which("chromedriver"):
        return "no chromedriver on this machine (apt-get install chromium-driver, as .ci/run does)"
    return None


def chromium(width: int = 1400, height: int = 1000):
    """A headless Chromium WebDriver that records the page's console messages (``driver.get_log('browser')``)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = next(shutil.which(n) for n in CHROMIUM_NAMES if shutil.which(n))
    for argument in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        f"--window-size={width},{height}",
        "--allow-file-access-from-files",
    ):
        options.add_argument(argument)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(options=options, service=Service(shutil.which("chromedriver")))


def open_page(driver, page) -> float:
    """Load ``page`` from disk; the navigation's load time (ms) once the page's script has run."""
    driver.get(page.resolve().as_uri())
    deadline = time.monotonic() + 20
    while driver.execute_script("return document.body.dataset.ready") != "1":
        assert time.monotonic() < deadline, "the page's script never finished"
        time.sleep(0.05)
    return driver.execute_script(
        "const n = performance.getEntriesByType('navigation')[0]; return n.loadEventEnd || performance.now();"
    )
