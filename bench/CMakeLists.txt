# Google Benchmark programs (the whole-pipeline figures come from bench_pipeline.py).
add_executable(bench_update bench_update.cpp)
target_link_libraries(bench_update PRIVATE lanteri_core benchmark::benchmark)
