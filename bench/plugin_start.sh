#!/usr/bin/env bash
# How fast maam-plugin listens after it is started, as the engine starts it: N starts through
# maam-host (the checkbox off, the dome sample), min / median / max of the time until its port
# accepts, against the 200 ms target.
#   bench/plugin_start.sh [BUILD_DIR] [N]
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
build="$(cd "${1:-$src/build}" && pwd)"; n="${2:-20}"
work="$(mktemp -d "${TMPDIR:-/tmp}/maam_plugin_start.XXXXXX")"
trap 'rm -rf "$work"' EXIT
"$build/maam-to-dialect" --input "$build/samples/dome/waypoint" --output "$work/dome.gcode" 2>/dev/null
echo '{"maam_enable": false, "maam_machine": "reference_platform_bc"}' > "$work/off.json"
for i in $(seq "$n"); do
  "$build/maam-host" --plugin "$build/maam-plugin" --plugin-arg=--profiles --plugin-arg="$src/machine_profiles" \
    --input "$work/dome.gcode" --settings "$work/off.json" --output "$work/out.gcode" --summary "$work/s$i.json" 2>/dev/null
done
python3 - "$work" "$n" <<'PY'
import json, statistics, sys
work, n = sys.argv[1], int(sys.argv[2])
ms = sorted(json.load(open(f"{work}/s{i}.json"))["listen_ms"] for i in range(1, n + 1))
print(f"maam-plugin listened after {ms[0]:.1f} / {statistics.median(ms):.1f} / {ms[-1]:.1f} ms "
      f"(min / median / max of {n} starts; target 200 ms)")
PY
