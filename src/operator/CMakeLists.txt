# The operator's side: the simulated operator today, the workstation app next.
add_library(armada_operator STATIC source/simulated_operator.cpp)
add_library(armada::operator ALIAS armada_operator)
target_include_directories(armada_operator PUBLIC include PRIVATE source)
target_link_libraries(armada_operator PUBLIC armada::common armada::config
  PRIVATE armada::fleet armada::robot armada::sim armada::dds armada::msgs spdlog::spdlog fmt::fmt
  Threads::Threads)
armada_set_warnings(armada_operator)
