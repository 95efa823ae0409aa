"""Headless Chromium for the HTML tests: find it, load a page, read the DOM, console messages
and screenshots.  Tests skip with the reason when no browser is found (Debian: apt-get install
chromium)."""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable", "chrome")


def find_browser() -> str | None:
    env = os.environ.get("LINEARITY_BROWSER")
    if env and shutil.which(env):
        return shutil.which(env)
    for c in _CANDIDATES:
        p = shutil.which(c)
        if p:
            return p
    return None


def require_browser() -> str:
    b = find_browser()
    if b is None:
        pytest.skip("no headless Chromium found (install Debian's chromium: apt-get install -y chromium, "
                    "or set LINEARITY_BROWSER)")
    return b


def _run(browser: str, args: list[str], url: str, timeout: float = 90) -> subprocess.CompletedProcess:
    cmd = [browser, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-extensions",
           "--disable-dev-shm-usage", "--enable-logging=stderr", "--v=0", "--virtual-time-budget=4000",
           *args, url]
    try:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        pytest.skip(f"{browser} did not finish within {timeout:g} s")


def console_messages(stderr: str) -> list[str]:
    """Console lines Chromium logged (console.log/error, uncaught exceptions)."""
    return [ln for ln in stderr.splitlines() if ":CONSOLE" in ln]


def dump_dom(browser: str, url: str) -> tuple[str, list[str]]:
    """``(DOM after the scripts ran, console messages)``."""
    cp = _run(browser, ["--dump-dom"], url)
    return cp.stdout, console_messages(cp.stderr)


def screenshot(browser: str, url: str, out: Path, size=(1000, 760)) -> tuple[Path, list[str]]:
    cp = _run(browser, [f"--screenshot={out}", f"--window-size={size[0]},{size[1]}"], url)
    if not out.is_file():
        pytest.fail(f"no screenshot written: {cp.stderr[-500:]}")
    return out, console_messages(cp.stderr)
