#!/usr/bin/env bash
# The whole test suite, as CI runs it:
#   1. Release build with warnings as errors, all tests through CTest;
#   2. the installed CMake package used by a tiny consumer project (find_package(agrivo));
#   3. an AddressSanitizer + UndefinedBehaviorSanitizer build of the tests, run through CTest,
#      without the tests labelled 'acceptance' (whole simulated sequences through an odometer:
#      they measure accuracy, which the sanitizers do not change, at 10-50x the cost).
# Usage: scripts/run-tests.sh [--no-sanitize]
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
JOBS=${AGRIVO_JOBS:-$(nproc)}
SANITIZE=1
[ "${1:-}" = "--no-sanitize" ] && SANITIZE=0

echo "== [1/3] Release build (warnings as errors) and tests"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DAGRIVO_WERROR=ON
cmake --build build -j"$JOBS"
ctest --test-dir build --output-on-failure -j"$JOBS" --timeout 600

echo "== [2/3] Install and build a consumer project with find_package(agrivo)"
rm -rf build/install build/consumer
cmake --install build --prefix build/install >/dev/null
cmake -S tests/install_consumer -B build/consumer -G Ninja -DCMAKE_PREFIX_PATH="$ROOT/build/install"
cmake --build build/consumer -j"$JOBS"
build/consumer/agrivo_consumer

if [ "$SANITIZE" = 1 ]; then
  echo "== [3/3] ASan + UBSan build and tests"
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAGRIVO_WERROR=ON \
        -DAGRIVO_SANITIZE=ON -DAGRIVO_BUILD_BENCH=OFF
  cmake --build build-asan -j"$JOBS"
  # GStreamer's plugin scan (OpenCV's video backend) leaks inside dlopen'ed plugins that
  # LeakSanitizer cannot name; the video tests use OpenCV's FFmpeg backend under ASan.
  OPENCV_VIDEOIO_PRIORITY_GSTREAMER=0 \
  ASAN_OPTIONS=detect_leaks=1:fast_unwind_on_malloc=0:abort_on_error=1:strict_string_checks=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  LSAN_OPTIONS=suppressions="$ROOT/scripts/lsan.supp" \
    ctest --test-dir build-asan --output-on-failure -j"$JOBS" --timeout 1200 -LE acceptance
fi
echo "run-tests: all stages passed"
