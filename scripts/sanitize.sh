#!/usr/bin/env bash
# The reliability run: builds everything with clang, AddressSanitizer and UBSan into build-asan/,
# runs the C++ and Python suites on that build, then fuzzes each libFuzzer target briefly.
#   scripts/sanitize.sh                  as the test command runs it (FUZZ_SECONDS=5 per target)
#   FUZZ_SECONDS=0 scripts/sanitize.sh   suites only
# Longer fuzzing: scripts/fuzz.sh. Any sanitizer report fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
FUZZ_SECONDS=${FUZZ_SECONDS:-5}

echo "== sanitizer build (clang, ASan + UBSan, libFuzzer targets) -> build-asan/"
CC=clang CXX=clang++ cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DPython3_EXECUTABLE=/usr/bin/python3 -DLANTERI_SANITIZE=ON -DLANTERI_BUILD_FUZZERS=ON \
  -DLANTERI_BUILD_BENCH=OFF -DLANTERI_PYTHON_OUTPUT_DIR="$PWD/build-asan/python/lanteri" >/dev/null
cmake --build build-asan -j"$(nproc)"
# The package beside the sanitized extension: the add-on's Python files, linked.
for f in addon/lanteri/*; do
  [[ "$f" == *.so ]] || ln -sfn "$PWD/$f" build-asan/python/lanteri/
done

export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1

echo "== C++ tests (ASan + UBSan)"
(cd build-asan && ctest --output-on-failure -j"$(nproc)")

echo "== Python tests (ASan + UBSan)"
# Python itself is not instrumented: preload the runtime, and leave its own leaks alone.
# --capture=sys: a sanitizer report (written to fd 2) reaches the log instead of pytest.
# The tests on ../shared's scans (ICT heads of 12k-100k vertices, the bunny) are left to the plain
# suite: under ASan they run about ten times slower, most of this stage where ../shared is
# present, and the C++ suite above already runs the shared meshes under ASan. Here they skip as
# without ../shared ("shared test data not found"). So are the tests that fit the face template
# first (test_template_fit.py and four on the built-in bust, 30-60 s each under ASan): the C++
# suite runs the fit under ASan. -n: xdist's workers write to the same stderr, and a sanitizer's
# abort fails the worker's test.
LD_PRELOAD="$(clang -print-file-name=libclang_rt.asan-x86_64.so)" \
  ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 LANTERI_SHARED="$PWD/build-asan/no-shared-data" \
  LANTERI_ADDON_DIR="$PWD/build-asan/python" LANTERI_CLI="$PWD/build-asan/cli/lanteri" \
  PYTHONPATH="$PWD/build-asan/python" /usr/bin/python3 -m pytest -q -n "$(nproc)" -p no:cacheprovider --capture=sys tests/python \
  --ignore=tests/python/test_template_fit.py \
  --deselect tests/python/test_looks.py::test_sculpted_does_not_box_the_built_in_busts_lip \
  --deselect tests/python/test_looks.py::test_a_look_naming_template_planes_applies_where_the_planes_are \
  --deselect tests/python/test_looks.py::test_a_plane_in_two_patches_takes_its_named_look_in_both \
  --deselect tests/python/test_stylizer.py::test_the_sculpted_bust_has_no_dimples_inside_its_planes

if ((FUZZ_SECONDS > 0)); then
  echo "== fuzzing, ${FUZZ_SECONDS} s per target"
  scripts/fuzz.sh "$FUZZ_SECONDS"
fi
