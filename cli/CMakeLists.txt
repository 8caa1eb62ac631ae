find_package(nlohmann_json 3 REQUIRED)
add_executable(lanteri lanteri.cpp cli_common.cpp measure.cpp report.cpp checked_io.cpp)
target_link_libraries(lanteri PRIVATE lanteri_core nlohmann_json::nlohmann_json)
target_compile_options(lanteri PRIVATE -Wall -Wextra)
# The report's render script: found in the source tree from a build, else beside the installed
# program (../share/lanteri/render.py).
set(LANTERI_RENDER_SCRIPT ${PROJECT_SOURCE_DIR}/addon/lanteri/blender/render.py)
target_compile_definitions(lanteri PRIVATE LANTERI_RENDER_SCRIPT="${LANTERI_RENDER_SCRIPT}")
install(TARGETS lanteri RUNTIME DESTINATION bin)
install(FILES ${LANTERI_RENDER_SCRIPT} DESTINATION share/lanteri)
