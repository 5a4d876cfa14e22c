# The dispatcher: Dispatcher is the DDS-free decision core (unit-tested);
# DispatchService wires it to the queue topics (armada dispatch).
add_library(armada_dispatch STATIC
  source/dispatcher.cpp
  source/dispatch_service.cpp)
add_library(armada::dispatch ALIAS armada_dispatch)
target_include_directories(armada_dispatch PUBLIC include PRIVATE source)
target_link_libraries(armada_dispatch PUBLIC armada::config armada::common armada::msgs
  PRIVATE armada::dds spdlog::spdlog fmt::fmt Threads::Threads)
armada_set_warnings(armada_dispatch)
