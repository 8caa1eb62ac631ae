cmake_minimum_required(VERSION 3.18)
project(lanteri VERSION 0.1.0 LANGUAGES CXX)

# Release by default: the interactive loop is the product, and Debug Ceres/Eigen is 20x slower.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(LANTERI_BUILD_TESTS "Build the GoogleTest suite" ON)
option(LANTERI_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(LANTERI_BUILD_PYTHON "Build the pybind11 extension for /usr/bin/python3" ON)
# Reliability builds (scripts/sanitize.sh, scripts/fuzz.sh): AddressSanitizer + UBSan on every
# target, and the libFuzzer targets of tests/fuzz (clang only).
option(LANTERI_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(LANTERI_BUILD_FUZZERS "Build the libFuzzer targets in tests/fuzz (needs clang)" OFF)
# Where the extension lands; a sanitizer build puts its own beside itself, not in the add-on.
set(LANTERI_PYTHON_OUTPUT_DIR "${PROJECT_SOURCE_DIR}/addon/lanteri" CACHE PATH
    "Folder the _core extension is written to")
if(LANTERI_SANITIZE)
  # Line tables are all a sanitizer report's stack needs (file:line); full debug information
  # for Ceres's and Eigen's templates took most of this build's time.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer
                      $<IF:$<CXX_COMPILER_ID:Clang>,-gline-tables-only,-g>)
  add_link_options(-fsanitize=address,undefined)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    # One shared ASan runtime for programs and the Python extension alike: the Python tests
    # preload it, and the CLI they start inherits that preload.
    execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libclang_rt.asan-x86_64.so
                    OUTPUT_VARIABLE asan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
    get_filename_component(asan_runtime_dir "${asan_runtime}" DIRECTORY)
    add_link_options(-shared-libasan -Wl,-rpath,${asan_runtime_dir})
  endif()
endif()
if(LANTERI_BUILD_FUZZERS)
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage for libFuzzer, in every library
endif()

# Blender loads Debian's /usr/bin/python3; a pyenv python3 earlier on PATH must not be picked.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
set(PYTHON_EXECUTABLE ${Python3_EXECUTABLE})

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(OpenMesh REQUIRED)
find_package(CGAL REQUIRED)
find_package(OpenMP REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_subdirectory(core)
add_subdirectory(cli)

if(LANTERI_BUILD_PYTHON)
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
  find_package(pybind11 CONFIG REQUIRED)
  add_subdirectory(bindings)
endif()

if(LANTERI_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(LANTERI_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

if(LANTERI_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
