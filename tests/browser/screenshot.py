#!/usr/bin/env python3
"""A PNG screenshot of an HTML page in headless chromium, for the documentation.

Usage: screenshot.py PAGE.html OUT.png [--width 1040] [--height 6000] [--scale 0.6] [--colours 256]

The page is laid out --width CSS pixels wide and drawn at --scale; the blank rows under it are
cut off, and the image is written with a palette of its most frequent colours to stay small.
"""
import argparse
import pathlib
import sys
import tempfile

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import chromium  # noqa: E402
import png_image  # noqa: E402


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("page")
    parser.add_argument("out")
    parser.add_argument("--width", type=int, default=1040)
    parser.add_argument("--height", type=int, default=6000, help="CSS pixels; taller than the page")
    parser.add_argument("--scale", type=float, default=0.6)
    parser.add_argument("--colours", type=int, default=256)
    parser.add_argument("--chromium")
    a = parser.parse_args()
    browser = chromium.find(a.chromium)
    with tempfile.TemporaryDirectory() as tmp:
        shot = pathlib.Path(tmp) / "shot.png"
        chromium.FLAGS.append(f"--force-device-scale-factor={a.scale}")
        seconds = chromium.screenshot(browser, a.page, shot, a.width, a.height)
        width, height, channels, rows = png_image.read_png(shot)
    blank = bytes([255]) * (width * channels)
    while rows and rows[-1] == blank:
        rows.pop()
    if len(rows) == height:
        print(f"warning: the page is taller than {a.height} CSS pixels; raise --height", file=sys.stderr)
    png_image.write_indexed_png(a.out, width, len(rows), channels, rows, a.colours)
    print(f"{a.out}: {width}x{len(rows)}, {pathlib.Path(a.out).stat().st_size} bytes (rendered in {seconds:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
