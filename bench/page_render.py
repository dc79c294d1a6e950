#!/usr/bin/env python3
"""How long headless chromium takes to load and lay out a plan report page, browser start left out.

Usage: page_render.py PAGE.html [PAGE.html ...] [--runs 5] [--chromium PATH]

Each run loads the page in an iframe of a small wrapper page and logs, from the iframe's load
event after forcing its layout (reading the body's height), the milliseconds since the wrapper
started. Prints per page its size, the median and the slowest run.
"""
import argparse
import pathlib
import re
import statistics
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent.parent / "tests" / "browser"))
import chromium  # noqa: E402

WRAPPER = """<!DOCTYPE html><html><body>
<script>const t0 = performance.now();
function done(f) {{
  let h = -1;
  try {{ h = f.contentDocument.body.scrollHeight; }} catch (e) {{}}
  console.log('maam-render ' + (performance.now() - t0).toFixed(1) + ' ' + h);
}}</script>
<iframe style="width:1040px;height:2400px" onload="done(this)" src="{url}"></iframe>
</body></html>
"""


def one_run(browser, wrapper):
    # The wrapper reads the page's layout: file pages may reach each other only with this flag.
    code, _, err, _ = chromium.run(browser, ["--allow-file-access-from-files", "--enable-logging=stderr", "--v=0",
                                             "--dump-dom", wrapper.as_uri()])
    m = re.search(r"maam-render ([0-9.]+) (-?[0-9]+)", err)
    if code != 0 or not m:
        raise RuntimeError(f"chromium exits {code} without a timing line")
    if int(m.group(2)) <= 0:
        raise RuntimeError("the page's layout could not be read (no height)")
    return float(m.group(1)) / 1000.0, int(m.group(2))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("pages", nargs="+")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--chromium")
    a = parser.parse_args()
    browser = chromium.usable(a.chromium)
    if browser is None:
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        print("| page | size | load and layout, median | slowest | page height |")
        print("|---|---|---|---|---|")
        for page in map(pathlib.Path, a.pages):
            wrapper = pathlib.Path(tmp) / "wrapper.html"
            wrapper.write_text(WRAPPER.format(url=page.resolve().as_uri()))
            runs = [one_run(browser, wrapper) for _ in range(a.runs)]
            seconds = [s for s, _ in runs]
            print(f"| {page.name} | {page.stat().st_size / 1e6:.2f} MB | {statistics.median(seconds):.2f} s | "
                  f"{max(seconds):.2f} s | {runs[0][1]} px |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
