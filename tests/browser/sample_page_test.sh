#!/usr/bin/env bash
# The bundled dome's HTML plan report, written by maam-plan, opened in headless chromium: it loads
# without console messages, every figure is in the DOM, the screenshot is not blank (check_page.py).
# The same for the dome as tool-vector G-code (maam-plan --input FILE.gcode).
#   sample_page_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$(cd "$1" && pwd)"; src="$(cd "$2" && pwd)"
work="$(mktemp -d "${TMPDIR:-/tmp}/maam_browser.XXXXXX")"
trap 'rm -rf "$work"' EXIT
cd "$src"
"$build/maam-plan" --input "$build/samples/dome/waypoint" --machine reference_platform_bc --quiet \
  --output "$work/dome.gcode" --report "$work/dome.json" --report-html "$work/dome.html"
out="$(python3 "$src/tests/browser/check_page.py" "$work/dome.html" "$work/dome.png")" || { echo "$out"; exit 1; }
echo "$out"
case "$out" in SKIP:*) exit 0 ;; esac
"$build/maam-to-dialect" --input "$build/samples/dome/waypoint" --output "$work/dome_input.gcode" 2>/dev/null
"$build/maam-plan" --input "$work/dome_input.gcode" --machine reference_platform_bc --quiet \
  --output "$work/dome_from_gcode.gcode" --report-html "$work/dome_from_gcode.html"
python3 "$src/tests/browser/check_page.py" "$work/dome_from_gcode.html" "$work/dome_from_gcode.png"
echo "browser: 2 pages checked"
