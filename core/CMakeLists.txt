# Presets are data: looks/presets.json is compiled in, so nothing is read from disk at run time.
file(READ looks/presets.json PRESETS_JSON)
configure_file(looks/presets.cpp.in looks/presets.cpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS looks/presets.json)

# The C++ core, one folder per stage of the paper's pipeline:
#   mesh -> regions -> abstraction -> stylization (coarse solve) -> transfer
# and measure/, analysis of any mesh (eye-socket depth, Lanteri measurements, plane angles).
find_package(nlohmann_json 3 REQUIRED)

# The face template ships as a data file (scripts/make_face_template.py makes it) and is compiled
# into the library, so the CLI, Python and Blender need no path to find it.
set(face_template_json ${CMAKE_CURRENT_SOURCE_DIR}/regions/data/face_template.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${face_template_json})
file(READ ${face_template_json} LANTERI_FACE_TEMPLATE_JSON)
configure_file(regions/face_template_data.cpp.in
  ${CMAKE_CURRENT_BINARY_DIR}/face_template_data.cpp @ONLY)

add_library(lanteri_core STATIC
  progress.cpp
  mesh/mesh.cpp
  mesh/mesh_io.cpp
  mesh/builtin.cpp
  mesh/landmarks.cpp
  mesh/spatial.cpp
  regions/region_graph.cpp
  regions/vsa.cpp
  regions/face_template.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/face_template_data.cpp
  regions/deformation_graph.cpp
  regions/template_fit.cpp
  abstraction/abstraction.cpp
  stylization/region_transform.cpp
  stylization/lanteri_constraints.cpp
  stylization/coarse_jacobians.cpp
  stylization/coarse_solve.cpp
  transfer/skinning_pyramid.cpp
  transfer/smoothing_field.cpp
  transfer/harmonic.cpp
  transfer/anchor_correction.cpp
  transfer/fold_relief.cpp
  stylizer.cpp
  look.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/looks/presets.cpp
  measure/measure.cpp
)
target_include_directories(lanteri_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(lanteri_core
  PUBLIC Eigen3::Eigen Ceres::ceres OpenMP::OpenMP_CXX
  PRIVATE OpenMeshCore CGAL::CGAL nlohmann_json::nlohmann_json)
target_compile_options(lanteri_core PRIVATE -Wall -Wextra)
target_compile_definitions(lanteri_core PUBLIC _USE_MATH_DEFINES)
# Calls inside the core go straight to their target (no PLT through the extension module): the
# per-vertex and per-face loops of an update call small functions millions of times.
set_target_properties(lanteri_core PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
