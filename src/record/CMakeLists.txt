# armada record: every topic to MCAP (armada::mcap), the IDL text (armada::messages) as each channel's schema,
# camera frames and poses again as Foxglove's well-known types, and Foxglove layouts to view them with.
find_package(OpenSSL REQUIRED)
armada_add_library(record
  SOURCES source/recorder.cpp source/retention.cpp source/foxglove_views.cpp source/foxglove_layout.cpp
  PUBLIC armada::common armada::config armada::msgs armada::mcap nlohmann_json::nlohmann_json
  PRIVATE armada::dds armada::messages spdlog::spdlog fmt::fmt Threads::Threads
          OpenSSL::Crypto Eigen3::Eigen)
