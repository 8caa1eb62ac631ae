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
endforeach()
add_executable(fuzz_core fuzz_core.cpp)
target_link_libraries(fuzz_core PRIVATE lanteri_core)
# libFuzzer needs the static ASan runtime first: replace the build's shared-runtime link options.
foreach(target ${LANTERI_FUZZ_READERS} core)
  set_target_properties(fuzz_${target} PROPERTIES
    LINK_OPTIONS "-fsanitize=address,undefined;-fsanitize=fuzzer")
endforeach()
