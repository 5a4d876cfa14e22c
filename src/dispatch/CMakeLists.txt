# The dispatcher: Dispatcher is the DDS-free decision core (unit-tested: its
# offers, acknowledgements and releases; its recovery beside or after another
# dispatcher; its priority policies); DispatchService wires it to the queue
# topics (armada dispatch).
armada_add_library(dispatch
  SOURCES
    source/dispatch_service.cpp
    source/dispatcher.cpp
    source/dispatcher_recovery.cpp
    source/priority_policies.cpp
  PUBLIC armada::config armada::common armada::msgs
  PRIVATE armada::dds spdlog::spdlog fmt::fmt Threads::Threads)
