# The FLOAT service: detectors over DDS (armada float serve). RobotMonitor is
# DDS-free and unit-tested; FloatService wires it to the topics.
armada_add_library(float_service
  SOURCES
    source/alert_journal.cpp
    source/calibration_book.cpp
    source/float_service.cpp
    source/input_checks.cpp
    source/library_cache.cpp
    source/monitor_events.cpp
    source/monitor_status.cpp
    source/robot_monitor.cpp
  PUBLIC armada::float_core armada::config armada::common armada::msgs
  PRIVATE armada::messages armada::dds spdlog::spdlog fmt::fmt Threads::Threads)
