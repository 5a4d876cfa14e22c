# The dispatcher: Dispatcher is the DDS-free decision core (unit-tested);
# DispatchService wires it to the queue topics (armada dispatch).
armada_add_library(dispatch
  SOURCES source/dispatcher.cpp source/dispatch_service.cpp
  PUBLIC armada::config armada::common armada::msgs
  PRIVATE armada::dds spdlog::spdlog fmt::fmt Threads::Threads)
