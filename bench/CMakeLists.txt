# Benchmarks: built with the project, run by hand or with `cmake --build build --target benchmark`.
add_executable(bench_dds_roundtrip bench_dds_roundtrip.cpp)
target_link_libraries(bench_dds_roundtrip PRIVATE armada::dds armada::common CLI11::CLI11
  nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_definitions(bench_dds_roundtrip PRIVATE ARMADA_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
armada_set_warnings(bench_dds_roundtrip)

add_custom_target(benchmark
  COMMAND $<TARGET_FILE:bench_dds_roundtrip> --samples 2000
  DEPENDS bench_dds_roundtrip
  USES_TERMINAL
  COMMENT "Round-trip latency, loopback (SHM) against UDP-only loopback")

add_executable(float_bench float_bench.cpp)
target_link_libraries(float_bench PRIVATE armada::float_core CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)
target_compile_definitions(float_bench PRIVATE ARMADA_BENCH_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_compile_options(float_bench PRIVATE -fopenmp-simd)
armada_set_warnings(float_bench)

add_executable(dispatch_bench dispatch_bench.cpp)
target_link_libraries(dispatch_bench PRIVATE armada::fleet armada::dds armada::common CLI11::CLI11
  nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt)
target_compile_definitions(dispatch_bench PRIVATE ARMADA_BINARY="$<TARGET_FILE:armada>")
add_dependencies(dispatch_bench armada)
armada_set_warnings(dispatch_bench)

add_executable(fleet_eval fleet_eval.cpp)
target_link_libraries(fleet_eval PRIVATE armada::robot armada::float_core armada::common CLI11::CLI11
  nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt)
target_compile_definitions(fleet_eval PRIVATE ARMADA_BINARY="$<TARGET_FILE:armada>")
add_dependencies(fleet_eval armada)
armada_set_warnings(fleet_eval)

add_executable(sim_bench sim_bench.cpp)
target_link_libraries(sim_bench PRIVATE armada::sim armada::common CLI11::CLI11 nlohmann_json::nlohmann_json
  fmt::fmt)
armada_set_warnings(sim_bench)

add_executable(record_bench record_bench.cpp)
target_link_libraries(record_bench PRIVATE armada::mcap armada::dds armada::common CLI11::CLI11
  nlohmann_json::nlohmann_json spdlog::spdlog fmt::fmt)
target_compile_definitions(record_bench PRIVATE ARMADA_BINARY="$<TARGET_FILE:armada>")
add_dependencies(record_bench armada)
armada_set_warnings(record_bench)

add_executable(policy_bench policy_bench.cpp)
target_link_libraries(policy_bench PRIVATE armada::policy armada::zarr armada::sim armada::common CLI11::CLI11
  nlohmann_json::nlohmann_json fmt::fmt)
add_dependencies(policy_bench armada_torch_module)  # LibTorch's side, loaded at run time
armada_set_warnings(policy_bench)
