# The C++ core, one folder per stage of the paper's pipeline:
#   mesh -> regions -> abstraction -> stylization (coarse solve) -> transfer
add_library(lanteri_core STATIC
  mesh/mesh.cpp
  mesh/mesh_io.cpp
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
  stylizer.cpp
)
target_include_directories(lanteri_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lanteri_core
  PUBLIC Eigen3::Eigen Ceres::ceres OpenMP::OpenMP_CXX
  PRIVATE OpenMeshCore CGAL::CGAL)
target_compile_options(lanteri_core PRIVATE -Wall -Wextra)
target_compile_definitions(lanteri_core PUBLIC _USE_MATH_DEFINES)
