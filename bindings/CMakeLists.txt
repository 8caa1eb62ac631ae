# The private extension module `_core`, built for /usr/bin/python3 (the Python Blender loads) and
# placed inside the add-on package so `import lanteri` finds it.
pybind11_add_module(_core module.cpp bind_mesh.cpp bind_regions.cpp bind_stylizer.cpp bind_look.cpp
  bind_measure.cpp)
target_link_libraries(_core PRIVATE lanteri_core nlohmann_json::nlohmann_json)
set_target_properties(_core PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${LANTERI_PYTHON_OUTPUT_DIR}
  LIBRARY_OUTPUT_DIRECTORY_RELEASE ${LANTERI_PYTHON_OUTPUT_DIR}
  LIBRARY_OUTPUT_DIRECTORY_RELWITHDEBINFO ${LANTERI_PYTHON_OUTPUT_DIR})
