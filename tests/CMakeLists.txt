# GoogleTest suite of the C++ core: one test file per source file, mirroring core/.
#
# Tests that read public meshes from ../shared (beside the checkout) skip with a one-line
# reason when it is absent, so a fresh clone still runs the whole suite.
include(GoogleTest)

add_library(lanteri_test_support INTERFACE)
target_include_directories(lanteri_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/cpp)
target_link_libraries(lanteri_test_support INTERFACE lanteri_core GTest::gtest GTest::gtest_main)
target_compile_definitions(lanteri_test_support
  INTERFACE LANTERI_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")

# lanteri_add_test(<path under cpp/ without .cpp>): one executable per test file, named after it.
function(lanteri_add_test path)
  get_filename_component(name ${path} NAME)
  add_executable(${name} cpp/${path}.cpp)
  target_link_libraries(${name} PRIVATE lanteri_test_support)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  gtest_discover_tests(${name}
    DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 120 LABELS cpp)
endfunction()

lanteri_add_test(mesh/test_mesh)
lanteri_add_test(mesh/test_mesh_io)
lanteri_add_test(mesh/test_builtin)
lanteri_add_test(regions/test_region_graph)
lanteri_add_test(regions/test_vsa)
lanteri_add_test(regions/test_template_fit)
lanteri_add_test(abstraction/test_abstraction)
lanteri_add_test(stylization/test_coarse_energy)
lanteri_add_test(stylization/test_coarse_jacobians)
lanteri_add_test(stylization/test_coarse_solve)
lanteri_add_test(transfer/test_skinning_pyramid)
lanteri_add_test(transfer/test_smoothing_field)
lanteri_add_test(transfer/test_fold_relief)
lanteri_add_test(test_stylizer)
lanteri_add_test(test_look)
lanteri_add_test(measure/test_measure)
