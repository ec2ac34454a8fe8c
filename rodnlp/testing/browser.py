"""Headless Chromium for the tests of pages and HTML figures (Debian's ``chromium`` and
``chromium-driver`` packages, driven by selenium).

    with Browser() as b:
        errors = b.open("http://127.0.0.1:8000/")     # console errors of the page
        b.screenshot("home.png")
"""

from __future__ import annotations

import os
import shutil
import tempfile

__all__ = ["Browser", "chromium_paths"]

FLAGS = ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage", "--window-size=1280,900")
"""The flags of a closed machine: without the background-networking ones Chromium keeps
trying hosts it cannot reach."""


def chromium_paths() -> tuple[str, str] | None:
    """(chromium, chromedriver) if both are installed, else None."""
    c = shutil.which("chromium") or shutil.which("chromium-browser")
    d = shutil.which("chromedriver")
    return (c, d) if c and d else None


class Browser:
    """One headless Chromium; ``open(url)`` loads a page and returns its console errors."""

    def __init__(self):
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
        paths = chromium_paths()
        if paths is None:
            raise RuntimeError("headless Chromium is not installed (Debian: apt-get install chromium chromium-driver)")
        self._profile = tempfile.mkdtemp(prefix="rodnlp-chromium-")
        opts = webdriver.ChromeOptions()
        opts.binary_location = paths[0]
        for f in FLAGS:
            opts.add_argument(f)
        opts.add_argument(f"--user-data-dir={self._profile}")
        opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        self.driver = webdriver.Chrome(service=Service(paths[1]), options=opts)
        self.driver.set_page_load_timeout(60)

    def open(self, url: str, settle: float = 1.0) -> list[str]:
        """Load ``url``; the page's console messages of level SEVERE (errors, failed loads)."""
        import time
        self.driver.get(url)
        time.sleep(settle)
        return [e["message"] for e in self.driver.get_log("browser") if e.get("level") == "SEVERE"]

    def text(self) -> str:
        return self.driver.find_element("tag name", "body").text

    def run(self, script: str):
        return self.driver.execute_script(script)

    def screenshot(self, path: str) -> str:
        self.driver.save_screenshot(os.fspath(path))
        return os.fspath(path)

    def close(self) -> None:
        try:
            self.driver.quit()
        finally:
            shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
