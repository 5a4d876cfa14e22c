# armada experiment: the paper's studies in simulation — failure detection
# against baselines, and rounds of deployment and post-training per arm.
add_library(armada_experiment STATIC
  source/adaptation.cpp
  source/detection.cpp
  source/intervals.cpp
  source/post_training.cpp
  source/report.cpp)
add_library(armada::experiment ALIAS armada_experiment)
target_include_directories(armada_experiment PUBLIC include PRIVATE source)
target_link_libraries(armada_experiment PUBLIC armada::common armada::sim nlohmann_json::nlohmann_json
  PRIVATE armada::float armada::policy armada::demo armada::robot armada::export armada::analysis fmt::fmt spdlog::spdlog)
armada_set_warnings(armada_experiment)
