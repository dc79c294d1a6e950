#!/usr/bin/env bash
# Sets up a fresh Debian 12 machine for maam and builds it; then runs the sample plan or the tests.
#   installer/setup.sh run    install, build, plan the bundled sample (G-code + report in out/)
#   installer/setup.sh test   install, build, run the whole test suite
#   installer/setup.sh build  install and build only
#   installer/setup.sh deps   install only (installer/fuzz.sh builds a build of its own)
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
mode="${1:-build}"
build_dir="${MAAM_BUILD_DIR:-build}"
# Further CMake options, word-split (installer/sanitize.sh builds a sanitized copy with them).
read -r -a cmake_args <<< "${MAAM_CMAKE_ARGS:-}"

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libembree-dev libfcl-dev libccd-dev libqhull-dev libtinyobjloader-dev
  nlohmann-json3-dev libvalijson-dev libcli11-dev libfmt-dev libspdlog-dev libtbb-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  librsvg2-bin
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler python3
)

# The tests also run real programs users run: LinuxCNC's interpreter and a browser for the HTML
# report (the main job needs neither).
if [ "$mode" = test ]; then
  packages+=(linuxcnc-uspace chromium)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

[ "$mode" = deps ] && exit 0
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "${cmake_args[@]}"
cmake --build "$build_dir" --parallel "$(nproc)"

case "$mode" in
  build) ;;
  run)
    mkdir -p out
    "$build_dir/maam-plan" --input "$build_dir/samples/dome/waypoint" --machine reference_platform_bc \
      --output out/dome.gcode --report out/dome.report.json --report-html out/dome.report.html
    echo "setup: wrote out/dome.gcode, out/dome.report.json and out/dome.report.html"
    ;;
  test)
    # The released engine for the real_engine tests (reused when unchanged; without
    # ../shared/third_party it says so and those tests skip).
    MAAM_BUILD_DIR="$build_dir" installer/real-engine.sh build
    # LinuxCNC's realtime part refuses to run as root: its simulation runs as a user of its own.
    if [ "$(id -u)" -eq 0 ] && ! id maamsim >/dev/null 2>&1; then
      useradd --system --create-home --shell /usr/sbin/nologin maamsim
    fi
    ctest --test-dir "$build_dir" --output-on-failure --parallel "$(nproc)"
    ;;
  *)
    echo "usage: installer/setup.sh run|test|build|deps" >&2
    exit 2
    ;;
esac
