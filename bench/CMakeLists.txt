# Benchmarks are built with the project but run only on request (bench/README.md).
add_executable(maam-bench-plan plan_bench.cpp ${PROJECT_SOURCE_DIR}/planner/cli/process_heap.cpp)
target_include_directories(maam-bench-plan PRIVATE ${PROJECT_SOURCE_DIR}/planner/cli)
target_link_libraries(maam-bench-plan PRIVATE maam::planner maam_warnings CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)

add_executable(maam-bench-read read_bench.cpp)
target_link_libraries(maam-bench-read PRIVATE maam::planner maam_warnings)

find_package(benchmark REQUIRED)
add_executable(maam-bench-kernels kernels_bench.cpp)
target_link_libraries(maam-bench-kernels PRIVATE maam::planner maam_warnings benchmark::benchmark)
target_compile_definitions(maam-bench-kernels PRIVATE MAAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(maam-bench-collision collision_bench.cpp ${PROJECT_SOURCE_DIR}/planner/cli/process_heap.cpp)
target_include_directories(maam-bench-collision PRIVATE ${PROJECT_SOURCE_DIR}/planner/cli)
target_link_libraries(maam-bench-collision PRIVATE maam::planner maam_warnings CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)

add_executable(maam-bench-idle-nozzle idle_nozzle_bench.cpp)
target_link_libraries(maam-bench-idle-nozzle PRIVATE maam::planner maam_warnings CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json)
