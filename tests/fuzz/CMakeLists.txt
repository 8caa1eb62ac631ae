# libFuzzer targets (clang): one per mesh reader variant, and one for the core API.
#   scripts/fuzz.sh            ~10 minutes per target
#   scripts/sanitize.sh        a few seconds per target, as part of the test command
# Seed corpora are in corpus/<target>/; libFuzzer writes what it learns to a scratch copy.
set(LANTERI_FUZZ_READERS obj ply_ascii ply_binary stl_ascii stl_binary off)
foreach(variant ${LANTERI_FUZZ_READERS})
  add_executable(fuzz_${variant} fuzz_read.cpp)
  string(TOUPPER ${variant} upper)
  target_compile_definitions(fuzz_${variant} PRIVATE LANTERI_FUZZ_${upper})
  target_link_libraries(fuzz_${variant} PRIVATE lanteri_core)
  target_link_options(fuzz_${variant} PRIVATE -fsanitize=fuzzer)
endforeach()
add_executable(fuzz_core fuzz_core.cpp)
target_link_libraries(fuzz_core PRIVATE lanteri_core)
target_link_options(fuzz_core PRIVATE -fsanitize=fuzzer)
