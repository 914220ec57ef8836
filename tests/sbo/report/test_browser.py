"""report.html in a real browser: headless Chromium (Debian's ``chromium`` + ``chromium-driver``,
driven by selenium) opens the page of a small landing run from disk, every figure decodes
(natural width > 0), the console has no error, and the page loads nothing but itself.

``.ci/run`` installs the two Debian packages when they are missing; outside CI the test skips
without them. Run as a script it saves a screenshot of a run's page::

    python tests/sbo/report/test_browser.py RUN_DIR docs/figures/report_screenshot.png
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import sys
from pathlib import Path

import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")
IN_CI = bool(os.environ.get("CI"))

#: A small landing run: 12 Sobol points, 2 iterations, no tuning, a short search.
LANDING_SMALL = [
    "--initial",
    "12",
    "--iterations",
    "2",
    "--trials",
    "0",
    "--starts",
    "8",
    "--steps",
    "40",
    "--quiet",
]


def chrome(width: int = 1200, height: int = 900):
    """A headless Chromium WebDriver (browser console and network events logged)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for arg in (
        "--headless=new",
        "--no-sandbox",  # CI runs as root
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--hide-scrollbars",
        f"--window-size={width},{height}",
    ):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)


def requested_urls(driver) -> list[str]:
    """Every URL the page asked the network stack for (from the performance log)."""
    urls = []
    for entry in driver.get_log("performance"):
        msg = json.loads(entry["message"])["message"]
        if msg.get("method") == "Network.requestWillBeSent":
            urls.append(msg["params"]["request"]["url"])
    return urls


IMAGES_JS = """
return Array.from(document.images).map(i => ({
    complete: i.complete, w: i.naturalWidth, h: i.naturalHeight, src: i.src.slice(0, 22)}));
"""


def screenshot(page: Path, png: Path, width: int = 1200) -> Path:
    """Save a full-page screenshot of ``page`` (a report.html) to ``png``."""
    driver = chrome(width)
    try:
        driver.get(page.resolve().as_uri())
        height = driver.execute_script("return document.documentElement.scrollHeight")
        metrics = {"width": width, "height": int(height), "deviceScaleFactor": 1, "mobile": False}
        driver.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", metrics)
        driver.save_screenshot(str(png))
    finally:
        driver.quit()
    return png


@pytest.fixture(scope="module")
def browser():
    if not (CHROMIUM and CHROMEDRIVER):
        if IN_CI:
            pytest.fail("chromium and chromedriver must be installed in CI (.ci/run does it)")
        pytest.skip(
            "chromium / chromedriver not installed (apt-get install chromium chromium-driver)"
        )
    if not IN_CI:
        pytest.importorskip("selenium")  # in CI a missing selenium is an error (chrome() raises)
    driver = chrome()
    yield driver
    driver.quit()


@pytest.fixture(scope="module")
def landing_run(tmp_path_factory):
    pytest.importorskip("jsbsim")
    from sbo.optimize import main

    out = tmp_path_factory.mktemp("browser") / "run"
    assert main([*LANDING_SMALL, "--out", str(out)]) == 0
    return out


def test_report_page_loads_with_every_figure_and_no_error(browser, landing_run):
    page = landing_run / "report.html"
    url = page.resolve().as_uri()
    browser.get(url)
    images = browser.execute_script(IMAGES_JS)
    # trajectories, best loss, inputs, surrogate accuracy
    assert len(images) == 4, images
    for img in images:
        assert img["complete"] and img["w"] > 0 and img["h"] > 0, img
        assert img["src"].startswith("data:image/png;base64")
    severe = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert severe == []
    external = [u for u in requested_urls(browser) if u != url and not u.startswith("data:")]
    assert external == []
    headings = [h.text for h in browser.find_elements("tag name", "h2")]
    assert "Trajectories: nominal and optimised" in headings
    assert "Inputs against their bounds" in headings
    assert browser.find_element("css selector", ".state").text.startswith("Stopped.")


def test_running_page_reloads_itself(browser, landing_run, tmp_path):
    """The page written during a run carries the reload tag and still loads cleanly."""
    from sbo.report.run_report import write_report
    from sbo.result import Result

    res = Result.load_json(landing_run / "results.json")
    write_report(dataclasses.replace(res, stop_reason="running"), tmp_path, running=True)
    browser.get((tmp_path / "report.html").resolve().as_uri())
    meta = browser.find_element("css selector", 'meta[http-equiv="refresh"]')
    assert meta.get_attribute("content") == "5"
    assert all(i["w"] > 0 for i in browser.execute_script(IMAGES_JS))
    assert [e for e in browser.get_log("browser") if e["level"] == "SEVERE"] == []


if __name__ == "__main__":  # pragma: no cover - docs screenshot
    print(screenshot(Path(sys.argv[1]) / "report.html", Path(sys.argv[2])))
