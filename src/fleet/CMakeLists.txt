# What robots and operators run on the queue topics: the DDS-free session cores and their DDS shells.
add_library(armada_fleet STATIC
  source/operator_agent.cpp
  source/operator_session.cpp
  source/robot_session.cpp
  source/robot_queue_agent.cpp)
add_library(armada::fleet ALIAS armada_fleet)
target_include_directories(armada_fleet PUBLIC include PRIVATE source)
target_link_libraries(armada_fleet PUBLIC armada::common armada::msgs
  PRIVATE armada::dds spdlog::spdlog fmt::fmt Threads::Threads)
armada_set_warnings(armada_fleet)
