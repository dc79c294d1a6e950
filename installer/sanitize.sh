#!/usr/bin/env bash
# The whole test suite under AddressSanitizer (with its leak checker) and UndefinedBehaviorSanitizer,
# not part of the default test run: sets up as `installer/setup.sh test` does, builds everything with
# g++ -fsanitize=address,undefined into build-asan (-O1, line tables) and runs every test there. Any
# sanitizer report ends the process it happens in with an error, so the test it ran in fails. The
# output, with the sanitizers' reports, goes to build-asan/sanitize.log as well.
#   installer/sanitize.sh
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$here"
mkdir -p build-asan
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=0:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
# The tests that measure resident memory know a sanitized build keeps freed memory in quarantine.
export MAAM_SANITIZED=1
start=$(date +%s)
# -O1 with line tables: a third of -O2 -g's build time on two cores, and reports still name lines.
# Warnings are the normal build's to refuse: GCC 12 warns falsely inside std::regex under ASan.
CXXFLAGS="-g1" MAAM_BUILD_DIR=build-asan \
  MAAM_CMAKE_ARGS="-DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -DMAAM_SANITIZE=ON -DMAAM_WERROR=OFF" \
  installer/setup.sh test 2>&1 | tee build-asan/sanitize.log
echo "sanitize: the whole suite passed under ASan+UBSan in $(( $(date +%s) - start )) s" | tee -a build-asan/sanitize.log
