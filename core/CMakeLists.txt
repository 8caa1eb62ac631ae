# Presets are data: looks/presets.json is compiled in, so nothing is read from disk at run time.
file(READ looks/presets.json PRESETS_JSON)
configure_file(looks/presets.cpp.in looks/presets.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS looks/presets.json)

# The C++ core, one folder per stage of the paper's pipeline:
#   mesh -> regions -> abstraction -> stylization (coarse solve) -> transfer
add_library(lanteri_core STATIC
  mesh/mesh.cpp
  mesh/builtin.cpp
  regions/region_graph.cpp
  regions/vsa.cpp
  abstraction/abstraction.cpp
  stylization/region_transform.cpp
  stylization/lanteri_constraints.cpp
  stylization/coarse_jacobians.cpp
  stylization/coarse_solve.cpp
  transfer/skinning_pyramid.cpp
  transfer/smoothing_field.cpp
  transfer/harmonic.cpp
  transfer/anchor_correction.cpp
  stylizer.cpp
  look.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/looks/presets.cpp
)
target_include_directories(lanteri_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lanteri_core
  PUBLIC Eigen3::Eigen Ceres::ceres OpenMP::OpenMP_CXX
  PRIVATE OpenMeshCore CGAL::CGAL nlohmann_json::nlohmann_json)
target_compile_options(lanteri_core PRIVATE -Wall -Wextra)
target_compile_definitions(lanteri_core PUBLIC _USE_MATH_DEFINES)
