add_executable(armada
  source/main.cpp
  source/command_analyze.cpp
  source/console_module.cpp
  source/command_demo.cpp
  source/command_export.cpp
  source/command_experiment.cpp
  source/command_topics.cpp
  source/command_config.cpp
  source/command_dispatch.cpp
  source/command_doctor.cpp
  source/command_float.cpp
  source/command_float_serve.cpp
  source/command_float_bench.cpp
  source/command_float_library.cpp
  source/command_record.cpp
  source/command_policy.cpp
  source/command_robot.cpp
  source/command_sim.cpp
  source/command_sim_float.cpp
  source/command_sim_people.cpp
  source/command_sim_view.cpp)
target_include_directories(armada PRIVATE source)
target_link_libraries(armada PRIVATE armada::dds armada::messages armada::sim_bridge armada::float_core armada::float_service armada::dispatch armada::fleet armada::operator_app armada::console_api armada::record armada::recording armada::analysis armada::demo armada::experiment armada::exporter armada::robot armada::policy armada::zarr armada::sim armada::config armada::common
  CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads)
target_compile_definitions(armada PRIVATE ARMADA_VERSION="${PROJECT_VERSION}")
# The modules come with the executable in a build, though it runs without them.
add_dependencies(armada armada_console_module armada_torch_module)
armada_set_warnings(armada)
install(TARGETS armada RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)
