# armada record: every topic to MCAP (armada::mcap), the IDL text (armada::messages) as each channel's schema,
# and camera frames and poses again as Foxglove's well-known types (source/foxglove_views.hpp).
find_package(OpenSSL REQUIRED)
armada_add_library(record
  SOURCES source/recorder.cpp source/retention.cpp source/foxglove_views.cpp
  PUBLIC armada::common armada::config armada::msgs armada::mcap
  PRIVATE armada::dds armada::messages spdlog::spdlog fmt::fmt Threads::Threads
          OpenSSL::Crypto Eigen3::Eigen nlohmann_json::nlohmann_json)
