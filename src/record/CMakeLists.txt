# armada record: every topic to MCAP (armada::mcap), the IDL text (armada::messages) as each channel's schema.
armada_add_library(record
  SOURCES source/recorder.cpp source/retention.cpp
  PUBLIC armada::common armada::config
  PRIVATE armada::dds armada::mcap armada::messages spdlog::spdlog fmt::fmt Threads::Threads)
