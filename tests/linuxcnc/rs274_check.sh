#!/usr/bin/env bash
# LinuxCNC's own interpreter (rs274, from Debian's linuxcnc-uspace) reads the G-code of every
# LinuxCNC profile as written: the bundled dome and, when the shared data is there, simple_curve and
# bunnyHead. Each file must run to its end: as many motions interpreted as G0/G1 lines written.
#   rs274_check.sh BUILD_DIR SOURCE_DIR [SHARED_DIR]
set -euo pipefail
build="$(cd "$1" && pwd)"; src="$(cd "$2" && pwd)"; shared="${3:-}"
[ -n "$shared" ] && [ -d "$shared" ] && shared="$(cd "$shared" && pwd)"
if ! command -v rs274 >/dev/null; then
  echo "SKIP: rs274 not found (Debian package linuxcnc-uspace; installer/setup.sh test installs it)"
  exit 0
fi
work="$(mktemp -d "${TMPDIR:-/tmp}/maam_rs274.XXXXXX")"
trap 'rm -rf "$work"' EXIT
cd "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }

# rs274 runs a file to the end or stops at the first line it refuses; returns the motions it made.
interpret() {
  local file="$1" log="$2"
  set +e
  timeout 600 rs274 -g "$file" "$file.canon" < /dev/null > "$log" 2>&1
  local rc=$?
  set -e
  [ $rc -eq 0 ] || return 1
  grep -c -E 'STRAIGHT_(FEED|TRAVERSE)' "$file.canon" || true
}

models=("$build/samples/dome/waypoint:z")
for m in simple_curve:z bunnyHead:y; do
  dir="$shared/datasets/maam-reference/models/${m%%:*}/waypoint"
  if [ -n "$shared" ] && [ -d "$dir" ]; then models+=("$dir:${m##*:}"); else echo "note: ${m%%:*} not found; the dome only"; fi
done

profiles=$(python3 - "$src/machine_profiles" <<'PY'
import json, pathlib, sys
for p in sorted(pathlib.Path(sys.argv[1]).glob("*.json")):
    if json.load(open(p))["gcode"].get("controller") == "linuxcnc": print(p.stem)
PY
)
[ -n "$profiles" ] || fail "no profile has gcode.controller linuxcnc"

checked=0
for profile in $profiles; do
  for entry in "${models[@]}"; do
    input="${entry%:*}"; up="${entry##*:}"
    name="$profile.$(basename "$(dirname "$input")").ngc"
    "$build/maam-plan" --input "$input" --up-axis "$up" --machine "$src/machine_profiles/$profile.json" --no-collision \
      --output "$name" > /dev/null 2>&1 || fail "maam-plan failed for $name"
    moves=$(grep -c -E '^G[01]( |$)' "$name")
    made=$(interpret "$name" "$name.log") || fail "rs274 refused $name: $(tail -3 "$name.log")"
    [ "$made" = "$moves" ] || fail "$name: rs274 interpreted $made of $moves moves: $(tail -3 "$name.log")"
    long=$(awk 'length > 252' "$name" | wc -l)
    [ "$long" = 0 ] || fail "$name: $long lines longer than 252 characters"
    echo "$name: $moves moves, all interpreted by rs274"
    checked=$((checked + 1))
  done
done

# The check itself can fail: what the generic dialect writes (an E word) is refused.
probe="$(echo $profiles | cut -d' ' -f1).dome.ngc"
{ head -20 "$probe"; echo "G92 E0"; echo "M2"; } > refused.ngc
if interpret refused.ngc refused.log > /dev/null; then fail "rs274 accepted an E word: the check proves nothing"; fi
echo "control: rs274 refuses an E word ($(tail -2 refused.log | head -1))"
echo "rs274 accepted $checked files"
