#!/usr/bin/env python3
"""Opens maam's HTML plan report in headless chromium and checks what a reader would see.

Usage: check_page.py PAGE.html SCREENSHOT.png [--chromium PATH]

Checks: the page loads with no console message, every figure is in the DOM, nothing is loaded
from outside, and the screenshot is not blank (many distinct colours, the tip-speed band's colour
and the plan's trace colour present). Prints "SKIP: ..." and exits 0 only when the browser cannot
start at all.
"""
import argparse
import pathlib
import re
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import chromium  # noqa: E402
import png_image  # noqa: E402

FIGURES = ["summary", "fig-tip-speed", "fig-rotary-axes", "fig-toolpaths", "fig-speed-histogram", "fig-machine",
           "svg-tip-speed", "svg-rotary-axes", "svg-toolpaths", "svg-speed-histogram", "svg-machine-zero",
           "svg-machine-planned", "tip-speed-band", "tip-speed-planned", "lists"]
BAND = bytes.fromhex("d5ecd4")      # kBandFill
PLANNED = bytes.fromhex("1f5fbf")   # the planned series
MIN_COLOURS = 300


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("page")
    parser.add_argument("screenshot")
    parser.add_argument("--chromium")
    parser.add_argument("--width", type=int, default=1040)
    parser.add_argument("--height", type=int, default=2400)
    a = parser.parse_args()
    browser = chromium.usable(a.chromium)
    if browser is None:
        return 0

    problems = []
    page = pathlib.Path(a.page)
    dom, console, load_s = chromium.dom_and_console(browser, page)
    for message in console:
        problems.append(f"console: {message}")
    for fig in FIGURES:
        if f'id="{fig}"' not in dom:
            problems.append(f"figure #{fig} is not in the DOM")
    for attr, value in re.findall(r'\b(src|href|xlink:href)="([^"]*)"', dom):
        if not value.startswith("#"):
            problems.append(f"loads from outside the page: {attr}=\"{value}\"")
    if "id=\"consistency\"" in dom:
        problems.append("the page says its figures and its report disagree")

    shot_s = chromium.screenshot(browser, page, a.screenshot, a.width, a.height)
    width, height, channels, rows = png_image.read_png(a.screenshot)
    colours = png_image.colours(rows, channels)
    white = colours.get(b"\xff\xff\xff", 0)
    inked = 1.0 - white / float(width * height)
    if len(colours) < MIN_COLOURS:
        problems.append(f"screenshot has {len(colours)} distinct colours, fewer than {MIN_COLOURS}: blank or broken")
    if inked < 0.05:
        problems.append(f"screenshot is {100 * (1 - inked):.1f}% white")
    if colours.get(BAND, 0) < 1000:
        problems.append(f"the band's colour #{BAND.hex()} covers {colours.get(BAND, 0)} pixels, expected the band")
    if colours.get(PLANNED, 0) < 200:
        problems.append(f"the plan's colour #{PLANNED.hex()} covers {colours.get(PLANNED, 0)} pixels")

    print(f"{page.name}: {page.stat().st_size} bytes, DOM loaded in {load_s:.1f} s, screenshot {width}x{height} in "
          f"{shot_s:.1f} s: {len(colours)} colours, {100 * inked:.0f}% inked, band {colours.get(BAND, 0)} px, "
          f"{len(console)} console messages")
    for p in problems:
        print(f"FAIL: {p}")
    if not problems:
        print("page checked: loads cleanly, every figure present, screenshot not blank")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
