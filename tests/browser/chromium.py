"""Runs Debian's headless chromium on a local page: its DOM with the console, and screenshots.

What works with chromium 120 and later on Debian 12 as root in a container: --headless with
--no-sandbox and --disable-gpu; console messages of the page come on stderr as
"INFO:CONSOLE(line)] "text", source: URL (line)" with --enable-logging=stderr --v=0.
"""
import pathlib
import shutil
import subprocess
import time

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--no-first-run",
         "--disable-extensions", "--disable-background-networking", "--mute-audio"]


class CannotStart(Exception):
    """The browser is missing or does not run here: the caller skips."""


def find(name=None):
    for candidate in ([name] if name else []) + ["chromium", "chromium-browser", "google-chrome"]:
        path = shutil.which(candidate)
        if path:
            return path
    raise CannotStart("no chromium on PATH (Debian: apt-get install chromium)")


def run(browser, args, timeout_s=180):
    """(returncode, stdout, stderr, seconds) of one browser run."""
    start = time.monotonic()
    try:
        p = subprocess.run([browser] + FLAGS + args, capture_output=True, text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired as e:
        raise RuntimeError(f"chromium did not finish in {timeout_s} s: {' '.join(args)}") from e
    return p.returncode, p.stdout, p.stderr, time.monotonic() - start


def check_starts(browser):
    """Raises CannotStart unless the browser renders a trivial page."""
    try:
        code, out, err, _ = run(browser, ["--dump-dom", "data:text/html,<p id=maam-ok>ok</p>"], timeout_s=120)
    except (OSError, RuntimeError) as e:
        raise CannotStart(str(e)) from e
    if code != 0 or 'id="maam-ok"' not in out:
        tail = " | ".join(line for line in err.splitlines()[-5:] if line.strip())
        raise CannotStart(f"chromium exits {code} on a trivial page: {tail}")


def usable(name=None):
    """The browser's path once it renders a trivial page; None, with a "SKIP: ..." line, when it cannot."""
    try:
        browser = find(name)
        check_starts(browser)
        return browser
    except CannotStart as e:
        print(f"SKIP: {e}")
        return None


def dom_and_console(browser, page):
    """The page's DOM after loading, and its console messages (each "text (source)")."""
    url = pathlib.Path(page).resolve().as_uri()
    code, out, err, seconds = run(browser, ["--enable-logging=stderr", "--v=0", "--dump-dom", url])
    if code != 0:
        raise RuntimeError(f"chromium exits {code} dumping {page}")
    console = [line.split("] ", 1)[-1] for line in err.splitlines() if ":CONSOLE" in line]
    return out, console, seconds


def screenshot(browser, page, png, width, height):
    """Renders the page into `png` at width x height CSS pixels; returns the seconds it took."""
    url = pathlib.Path(page).resolve().as_uri()
    code, _, err, seconds = run(browser, [f"--screenshot={png}", f"--window-size={width},{height}", url])
    if code != 0 or not pathlib.Path(png).exists():
        raise RuntimeError(f"chromium exits {code} without a screenshot: {err.splitlines()[-1:]}")
    return seconds
