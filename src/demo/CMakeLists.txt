# armada demo: a simulated fleet as separate processes on one machine, watched
# live, then analysed, reported and exported from its own recording.
armada_add_library(demo
  SOURCES source/demo.cpp
  PUBLIC armada::common armada::sim_failure_mix nlohmann_json::nlohmann_json
  PRIVATE armada::sim armada::policy armada::analysis armada::exporter armada::recording armada::record armada::float_core
    armada::dds fmt::fmt spdlog::spdlog)
