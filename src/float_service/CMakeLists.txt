# The FLOAT service: detectors over DDS (armada float serve). RobotMonitor is
# DDS-free and unit-tested; FloatService wires it to the topics.
add_library(armada_float_service STATIC
  source/calibration_book.cpp
  source/float_service.cpp
  source/library_cache.cpp
  source/robot_monitor.cpp)
add_library(armada::float_service ALIAS armada_float_service)
target_include_directories(armada_float_service PUBLIC include PRIVATE source)
target_link_libraries(armada_float_service PUBLIC armada::float armada::config armada::common
  armada::msgs PRIVATE armada::dds spdlog::spdlog fmt::fmt Threads::Threads)
armada_set_warnings(armada_float_service)
