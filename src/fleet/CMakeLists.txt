# What robots and operators run on the queue topics: the DDS-free session cores and their DDS shells.
armada_add_library(fleet
  SOURCES
    source/operator_agent.cpp
    source/operator_session.cpp
    source/robot_session.cpp
    source/robot_queue_agent.cpp
  PUBLIC armada::common armada::msgs
  PRIVATE armada::dds spdlog::spdlog fmt::fmt Threads::Threads)
