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
  # -O1 and line tables only (-g1): 0.6 of the compile time of -O2 -g under the sanitizers, the
  # tests run as fast, and reports still name file and line of every frame, inlined ones too.
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
        "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" -DAGRIVO_WERROR=ON \
        -DAGRIVO_SANITIZE=ON -DAGRIVO_BUILD_BENCH=OFF
  cmake --build build-asan -j"$JOBS"
  # OpenCV's video backends that probe for devices leak inside libraries they load and unload
  # again (GStreamer's plugin scan; gPhoto2's USB port modules, tried when FFmpeg cannot open
  # a file), where LeakSanitizer cannot name them: the tests leave both out and read video
  # with FFmpeg. Allocations are unwound by frame pointers (ASan's fast default: agrivo is
  # built with them); for the full stack of a leak inside a library without them, run the
  # test again with ASAN_OPTIONS=fast_unwind_on_malloc=0 (about 1.5 times as slow).
  OPENCV_VIDEOIO_PRIORITY_GSTREAMER=0 OPENCV_VIDEOIO_PRIORITY_GPHOTO2=0 \
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  LSAN_OPTIONS=suppressions="$ROOT/scripts/lsan.supp" \
    ctest --test-dir build-asan --output-on-failure -j"$JOBS" --timeout 1200 -LE acceptance
fi
echo "run-tests: all stages passed"
