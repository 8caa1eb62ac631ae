find_package(nlohmann_json 3 REQUIRED)
add_executable(lanteri lanteri.cpp checked_io.cpp)
target_link_libraries(lanteri PRIVATE lanteri_core nlohmann_json::nlohmann_json)
target_compile_options(lanteri PRIVATE -Wall -Wextra)
