# Benchmarks are built with the project but only run on request (see bench/README.md).

add_executable(maam_read_bench read_bench.cpp)
target_link_libraries(maam_read_bench PRIVATE maam::planner maam_warnings)
