#!/usr/bin/env bash
# The released CuraEngine 5.5.0 in the loop, for tests: built from the unmodified sources in
# ../shared/third_party (relative to the repository root) and driven by a frontend of our own.
#   installer/real-engine.sh build
#       builds the engine into build/real-engine (reused while its inputs are unchanged);
#       without ../shared/third_party it says so and exits 0
#   installer/real-engine.sh slice --stl MODEL.stl --output OUT.gcode [--maam on|off|absent]
#       [--machine NAME] [--setting KEY=VALUE ...] [--summary FILE.json]
#       one real slice through the engine, maam-plugin started and stopped around it
#   installer/real-engine.sh path
#       prints the engine binary's path (exit 1 when it is not built)
# Environment: MAAM_THIRD_PARTY (default ../shared/third_party), MAAM_BUILD_DIR (default build),
# MAAM_ENGINE_JOBS (default 2), MAAM_ENGINE_OPT (default -O1), MAAM_REAL_ENGINE_DIR.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
glue="$here/installer/real-engine"
tp="${MAAM_THIRD_PARTY:-$here/../shared/third_party}"
build_dir="${MAAM_BUILD_DIR:-build}"
case "$build_dir" in /*) ;; *) build_dir="$here/$build_dir" ;; esac
out="${MAAM_REAL_ENGINE_DIR:-$build_dir/real-engine}"
engine_bin="$out/engine-build/CuraEngine"
jobs="${MAAM_ENGINE_JOBS:-2}"
opt="${MAAM_ENGINE_OPT:--O1}"

tarballs=(CuraEngine-5.5.0 CuraEngine_grpc_definitions-0.1.0 asio-grpc-2.6.0 semver-0.3.0
          Scripta_public-0.1.0 libArcus-5.3.0)
packages=(build-essential cmake ninja-build pkg-config
          libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev libprotoc-dev protobuf-compiler
          libboost-dev librange-v3-dev libpolyclipping-dev libstb-dev rapidjson-dev
          libspdlog-dev libfmt-dev libgtest-dev python3 python3-arcus)

say() { echo "real-engine: $*" >&2; }
die() { echo "real-engine: error: $*" >&2; exit 2; }

have_third_party() { [ -d "$tp" ]; }

install_packages() {
  local missing=() p
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  say "installing ${missing[*]}"
  local sudo_cmd=()
  [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

# Everything the built engine depends on: when none of it changed, the build is reused.
inputs_hash() {
  {
    for t in "${tarballs[@]}"; do sha256sum "$tp/$t.tar.gz" | cut -d' ' -f1; done
    find "$glue" -type f -name '*.cmake' -o -type f -name '*.h' | LC_ALL=C sort | xargs sha256sum
    sed -n '/^# build recipe: begin/,/^# build recipe: end/p' "${BASH_SOURCE[0]}"
    echo "opt=$opt"
    c++ --version | head -1
    cmake --version | head -1
    dpkg-query -W -f='${Package} ${Version}\n' libgrpc++-dev libprotobuf-dev libboost-dev 2>/dev/null || true
  } | sha256sum | cut -d' ' -f1
}

# build recipe: begin
build_engine() {
  local src="$out/src" t
  rm -rf "$out/src" "$out/arcus-build" "$out/engine-build" "$out/stamp"
  mkdir -p "$src"
  for t in "${tarballs[@]}"; do tar -xzf "$tp/$t.tar.gz" -C "$src"; done
  local common=(-G Ninja -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS_RELEASE=$opt -g0 -DNDEBUG"
                "-DCMAKE_C_FLAGS_RELEASE=$opt -g0 -DNDEBUG" -DCMAKE_CXX_STANDARD=20 -DCMAKE_CXX_STANDARD_REQUIRED=ON
                "-DCMAKE_PROJECT_TOP_LEVEL_INCLUDES=$glue/debian_deps.cmake"
                "-DMAAM_TP_SRC=$src" "-DMAAM_GLUE_DIR=$glue" -DMAAM_PROTO_OPT=-O0
                -Wno-dev)
  cmake -S "$src/libArcus-5.3.0" -B "$out/arcus-build" "${common[@]}" -DBUILD_SHARED_LIBS=ON \
    >"$out/arcus-configure.log" 2>&1 \
    || { tail -30 "$out/arcus-configure.log" >&2; die "libArcus configure failed (log: $out/arcus-configure.log)"; }
  cmake --build "$out/arcus-build" --parallel "$jobs" >"$out/arcus-build.log" 2>&1 \
    || { tail -30 "$out/arcus-build.log" >&2; die "libArcus build failed (log: $out/arcus-build.log)"; }
  # Unity batches of 8 halve the engine's compile time; the G-code of the test models is the same
  # byte for byte as from a build without them (Settings.cpp stays out, see debian_deps.cmake).
  cmake -S "$src/CuraEngine-5.5.0" -B "$out/engine-build" "${common[@]}" \
    -DCMAKE_UNITY_BUILD=ON -DCMAKE_UNITY_BUILD_BATCH_SIZE=8 -DCURA_ENGINE_VERSION=5.5.0 -DENABLE_ARCUS=ON -DENABLE_PLUGINS=ON -DENABLE_REMOTE_PLUGINS=OFF \
    -DENABLE_TESTING=OFF -DENABLE_BENCHMARKS=OFF -DEXTENSIVE_WARNINGS=OFF \
    "-DMAAM_ARCUS_LIB=$out/arcus-build/libArcus.so" "-DMAAM_ARCUS_INCLUDE=$src/libArcus-5.3.0/include" \
    >"$out/engine-configure.log" 2>&1 \
    || { tail -30 "$out/engine-configure.log" >&2; die "engine configure failed (log: $out/engine-configure.log)"; }
  cmake --build "$out/engine-build" --parallel "$jobs" >"$out/engine-build.log" 2>&1 \
    || { grep -m5 -B2 -A8 'error' "$out/engine-build.log" >&2 || tail -30 "$out/engine-build.log" >&2
         die "engine build failed (log: $out/engine-build.log)"; }
}
# build recipe: end

check_engine() {  # the engine must load our libArcus 5.3, never Debian's 4.13
  local arcus
  arcus="$(ldd "$engine_bin" | awk '/libArcus/ {print $3}')"
  [ "$arcus" = "$out/arcus-build/libArcus.so.5.3" ] || die "$engine_bin loads libArcus from '$arcus', not from $out/arcus-build"
  "$engine_bin" help 2>&1 | grep -q "Cura_SteamEngine version 5.5.0" || die "$engine_bin does not run as engine 5.5.0"
}

cmd_build() {
  if ! have_third_party; then
    say "$tp not found: the real engine is not built (its tests skip)"
    exit 0
  fi
  local t
  for t in "${tarballs[@]}"; do [ -f "$tp/$t.tar.gz" ] || die "$tp/$t.tar.gz is missing"; done
  install_packages
  mkdir -p "$out"
  local want
  want="$(inputs_hash)"
  if [ -x "$engine_bin" ] && [ -f "$out/stamp" ] && [ "$(cat "$out/stamp")" = "$want" ]; then
    say "reusing $engine_bin (inputs unchanged)"
    return 0
  fi
  say "building CuraEngine 5.5.0 ($opt, $jobs jobs) in $out"
  # Wall and CPU time: on a shared machine the CPU time says more about the build itself.
  local times_file="$out/build-time.txt" TIMEFORMAT='wall %0R s, cpu %0U s user + %0S s system'
  exec 3>&2
  { time build_engine 2>&3; } 2>"$times_file.tmp"
  check_engine
  tail -1 "$times_file.tmp" > "$times_file"; rm -f "$times_file.tmp"
  echo "$want" > "$out/stamp"
  say "built $engine_bin: $(cat "$times_file")"
}

cmd_path() {
  [ -x "$engine_bin" ] || { say "$engine_bin is not built (installer/real-engine.sh build)"; exit 1; }
  echo "$engine_bin"
}

# A Python that can import Debian's python3-arcus (a pyenv or venv python on PATH cannot).
arcus_python() {
  local py
  for py in /usr/bin/python3 python3; do
    if command -v "$py" >/dev/null && "$py" -c 'import Arcus' 2>/dev/null; then echo "$py"; return 0; fi
  done
  die "no python3 that imports Arcus (install python3-arcus)"
}

cmd_slice() {
  have_third_party || die "$tp not found: no real engine to slice with"
  [ -x "$engine_bin" ] || die "$engine_bin is not built: run installer/real-engine.sh build"
  local plugin="$build_dir/maam-plugin" maam=on a
  for a in "$@"; do case "$a" in --maam=*) maam="${a#--maam=}" ;; esac; done
  local prev=""
  for a in "$@"; do [ "$prev" = "--maam" ] && maam="$a"; prev="$a"; done
  if [ "$maam" != absent ] && [ ! -x "$plugin" ]; then
    die "$plugin is not built: run installer/setup.sh build"
  fi
  exec "$(arcus_python)" "$glue/cura_frontend.py" --engine "$engine_bin" \
    --proto "$out/src/CuraEngine-5.5.0/Cura.proto" --definitions "$tp/cura-definitions" \
    --package "$here/installer/cura/maam" --plugin "$plugin" --profiles "$here/machine_profiles" "$@"
}

mode="${1:-}"
[ $# -gt 0 ] && shift
case "$mode" in
  build) cmd_build ;;
  slice) cmd_slice "$@" ;;
  path) cmd_path ;;
  *) echo "usage: installer/real-engine.sh build | slice --stl MODEL.stl --output OUT.gcode [...] | path" >&2; exit 2 ;;
esac
