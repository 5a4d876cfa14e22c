# armada experiment: the paper's studies in simulation — failure detection
# against baselines, and rounds of deployment and post-training per arm.
armada_add_library(experiment
  SOURCES
    source/adaptation.cpp
    source/detection.cpp
    source/post_training.cpp
    source/report.cpp
    source/saved_rollouts.cpp
  PUBLIC armada::common armada::float_core armada::sim nlohmann_json::nlohmann_json
  PRIVATE armada::episode_store armada::policy armada::demo armada::exporter armada::analysis
    fmt::fmt spdlog::spdlog)
