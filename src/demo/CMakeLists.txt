# armada demo: a simulated fleet as separate processes on one machine, watched
# live, then analysed, reported and exported from its own recording.
add_library(armada_demo STATIC source/demo.cpp)
add_library(armada::demo ALIAS armada_demo)
target_include_directories(armada_demo PUBLIC include PRIVATE source)
target_link_libraries(armada_demo PUBLIC armada::common nlohmann_json::nlohmann_json
  PRIVATE armada::sim armada::policy armada::analysis armada::export armada::recording armada::float armada::dds fmt::fmt spdlog::spdlog)
armada_set_warnings(armada_demo)
