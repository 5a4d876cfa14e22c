find_package(Catch2 2.13 REQUIRED)
include(Catch)

set(ARMADA_TEST_OUTPUT_DIR ${CMAKE_BINARY_DIR}/test-output)

add_library(armada_test_support STATIC support/main.cpp support/process.cpp)
target_include_directories(armada_test_support PUBLIC support)
target_link_libraries(armada_test_support PUBLIC Catch2::Catch2)
target_compile_definitions(armada_test_support PUBLIC
  ARMADA_BINARY="$<TARGET_FILE:armada>"
  ARMADA_TEST_OUTPUT_DIR="${ARMADA_TEST_OUTPUT_DIR}"
  ARMADA_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
armada_set_warnings(armada_test_support)

# CTest splits test names at ';': a TEST_CASE named with one would silently run nothing.
file(GLOB_RECURSE ARMADA_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(source ${ARMADA_TEST_SOURCES})
  file(STRINGS ${source} bad_names REGEX "TEST_CASE\\(\"[^\"]*;")
  if(bad_names)
    message(FATAL_ERROR "${source}: a TEST_CASE name holds ';', which CTest splits: ${bad_names}")
  endif()
endforeach()

# armada_add_test(<name> SOURCES ... LIBS ... [TIMEOUT s] [LABELS ...]): one executable, each TEST_CASE a CTest test.
function(armada_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE armada_test_support ${ARG_LIBS})
  armada_set_warnings(${name})
  add_dependencies(${name} armada)
  catch_discover_tests(${name}
    TEST_PREFIX "${name}: "
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} ENVIRONMENT "ARMADA_CONFIG_DIR=${CMAKE_SOURCE_DIR}/config" LABELS "${ARG_LABELS}")
endfunction()

armada_add_test(unit_tests
  SOURCES
    unit/test_cdr_roundtrip.cpp
    unit/test_checked_type.cpp
    unit/test_config.cpp
    unit/test_logging.cpp
    unit/test_profiles.cpp
    unit/test_watchdog.cpp
  LIBS armada::dds armada::config armada::common yaml-cpp)

# FLOAT against POT: the reference script runs first, as a CTest fixture.
find_program(DEBIAN_PYTHON python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
set(ARMADA_FLOAT_REFERENCE_DIR ${ARMADA_TEST_OUTPUT_DIR}/float-reference)
add_test(NAME float_reference_cases
  COMMAND ${DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/float/reference_cases.py ${ARMADA_FLOAT_REFERENCE_DIR})
set_tests_properties(float_reference_cases PROPERTIES FIXTURES_SETUP float_reference TIMEOUT 300)

add_executable(float_tests
  float/test_float_reference.cpp
  float/test_calibration.cpp
  float/test_library.cpp
  float/test_online.cpp
  float/test_float_eval.cpp
  float/test_detectors.cpp
  float/test_detector_run.cpp)
target_link_libraries(float_tests PRIVATE armada_test_support armada_float_test_data armada::float_core
  nlohmann_json::nlohmann_json)
target_compile_definitions(float_tests PRIVATE
  ARMADA_FLOAT_REFERENCE_DIR="${ARMADA_FLOAT_REFERENCE_DIR}")
armada_set_warnings(float_tests)
add_dependencies(float_tests armada)
catch_discover_tests(float_tests
  TEST_PREFIX "float_tests: "
  PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED float_reference)

armada_add_test(sim_tests
  SOURCES sim/test_sim.cpp sim/test_mujoco.cpp
  LIBS armada::sim)
target_include_directories(sim_tests PRIVATE ${CMAKE_SOURCE_DIR}/src/sim/source)

# The ONNX encoder against a tiny model made by python3-onnx, built first as a fixture.
set(ARMADA_ONNX_ENCODER_DIR ${ARMADA_TEST_OUTPUT_DIR}/onnx-encoder)
add_test(NAME onnx_tiny_encoder
  COMMAND ${DEBIAN_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/sim/make_tiny_encoder.py ${ARMADA_ONNX_ENCODER_DIR})
set_tests_properties(onnx_tiny_encoder PROPERTIES FIXTURES_SETUP onnx_encoder TIMEOUT 120)
add_executable(onnx_tests sim/test_onnx_encoder.cpp)
target_link_libraries(onnx_tests PRIVATE armada_test_support armada::sim armada::float_core)
target_compile_definitions(onnx_tests PRIVATE ARMADA_ONNX_ENCODER_DIR="${ARMADA_ONNX_ENCODER_DIR}")
armada_set_warnings(onnx_tests)
catch_discover_tests(onnx_tests
  TEST_PREFIX "onnx_tests: "
  PROPERTIES TIMEOUT 120 FIXTURES_REQUIRED onnx_encoder)

armada_add_test(dds_tests
  SOURCES
    integration/test_locators.cpp
    integration/test_participant.cpp
  LIBS armada::dds armada::common)

armada_add_test(process_tests
  SOURCES
    integration/test_pubsub_processes.cpp
    integration/test_cli.cpp
    integration/test_sim_cli.cpp
  LIBS nlohmann_json::nlohmann_json armada::sim)

# Deterministic FLOAT inputs shared by the FLOAT service tests.
add_library(armada_float_test_data STATIC support/synthetic_float.cpp)
target_include_directories(armada_float_test_data PUBLIC support)
target_link_libraries(armada_float_test_data PUBLIC armada::float_core Catch2::Catch2 PRIVATE fmt::fmt)
armada_set_warnings(armada_float_test_data)

armada_add_test(float_service_tests
  SOURCES float_service/test_robot_monitor.cpp
  LIBS armada::float_service armada_float_test_data fmt::fmt)

add_executable(float_input_peer float_service/input_peer.cpp)
target_link_libraries(float_input_peer PRIVATE armada::dds armada::common)
armada_set_warnings(float_input_peer)

armada_add_test(float_service_process_tests
  SOURCES float_service/test_float_service_processes.cpp
  LIBS armada::dds armada_float_test_data nlohmann_json::nlohmann_json fmt::fmt)
target_compile_definitions(float_service_process_tests PRIVATE
  FLOAT_INPUT_PEER="$<TARGET_FILE:float_input_peer>")
add_dependencies(float_service_process_tests float_input_peer)

add_executable(fleet_robots dispatch/fleet_robots.cpp)
target_link_libraries(fleet_robots PRIVATE armada::fleet armada::dds armada::common
  nlohmann_json::nlohmann_json fmt::fmt)
armada_set_warnings(fleet_robots)

armada_add_test(fleet_tests
  SOURCES fleet/test_robot_session.cpp fleet/test_operator_session.cpp
  LIBS armada::fleet)

armada_add_test(dispatch_tests
  SOURCES dispatch/test_dispatcher.cpp
  LIBS armada::dispatch fmt::fmt)

add_executable(request_peer dispatch/request_peer.cpp)
target_link_libraries(request_peer PRIVATE armada::fleet armada::dds armada::common
  nlohmann_json::nlohmann_json fmt::fmt)
armada_set_warnings(request_peer)

# Fleets with repeated SIGKILLs: each kill costs a participant lease (4 s).
armada_add_test(dispatch_process_tests
  TIMEOUT 300
  SOURCES dispatch/test_dispatch_processes.cpp
  LIBS armada::dds nlohmann_json::nlohmann_json fmt::fmt)
target_compile_definitions(dispatch_process_tests PRIVATE FLEET_ROBOTS="$<TARGET_FILE:fleet_robots>"
  REQUEST_PEER="$<TARGET_FILE:request_peer>")
add_dependencies(dispatch_process_tests fleet_robots request_peer)

# Chaos on the queue (label "chaos"): a short round in the suite; the long
# one, 10,000 requests, is `cmake --build build --target chaos_bench`.
armada_add_test(chaos_tests
  TIMEOUT 600
  SOURCES chaos/test_chaos.cpp
  LIBS armada::dds armada_float_test_data nlohmann_json::nlohmann_json fmt::fmt
  LABELS chaos)
target_compile_definitions(chaos_tests PRIVATE FLEET_ROBOTS="$<TARGET_FILE:fleet_robots>")
add_dependencies(chaos_tests fleet_robots)
add_custom_target(chaos_bench
  COMMAND ${CMAKE_COMMAND} -E env ARMADA_CHAOS_REQUESTS=10000 ARMADA_CHAOS_FLOAT_EPISODES=40
    ARMADA_CONFIG_DIR=${CMAKE_SOURCE_DIR}/config
    $<TARGET_FILE:chaos_tests>
  DEPENDS chaos_tests
  USES_TERMINAL
  COMMENT "Chaos: 10,000 requests while dispatchers and operators are SIGKILLed in turn; 120 episodes while FLOAT is")

armada_add_test(robot_tests
  SOURCES robot/test_rollout.cpp robot/test_rewind_player.cpp
  LIBS armada::robot armada::policy armada::sim fmt::fmt)

# Durable data: crash-safe writes, torn files, retention, and a full disk in a
# small filesystem each test mounts in its own mount namespace.
armada_add_test(durability_tests
  SOURCES durability/test_durable_files.cpp durability/test_disk_full.cpp
  LIBS armada::episode_store armada::float_core armada::float_service armada::mcap armada::record fmt::fmt)

# The example backend plugin, built as a user would, loaded by the robot node in the tests.
add_subdirectory(${CMAKE_SOURCE_DIR}/examples/backend_plugin ${CMAKE_BINARY_DIR}/examples/backend_plugin)

# A plugin whose state() always throws: the node must not move it.
add_library(throwing_backend MODULE robot/throwing_backend.cpp)
target_link_libraries(throwing_backend PRIVATE armada::backend_api yaml-cpp)
set_target_properties(throwing_backend PROPERTIES CXX_VISIBILITY_PRESET hidden)

armada_add_test(connect_tests
  TIMEOUT 300
  SOURCES robot/test_connect_robot.cpp
  LIBS armada::dds armada::episode_store armada::policy nlohmann_json::nlohmann_json fmt::fmt)
target_compile_definitions(connect_tests PRIVATE
  ARMADA_PYTHON="${ARMADA_PYTHON_EXECUTABLE}" ARMADA_PYTHON_MODULE_DIR="${ARMADA_PYTHON_MODULE_DIR}"
  ARMADA_BACKEND_PLUGIN="$<TARGET_FILE:point_arm_backend>" ARMADA_BUILD_DIR="${CMAKE_BINARY_DIR}" ARMADA_CMAKE="${CMAKE_COMMAND}"
  ARMADA_THROWING_PLUGIN="$<TARGET_FILE:throwing_backend>" ARMADA_PYTHON_INSTALL_DIR="${ARMADA_PYTHON_INSTALL_DIR}")
add_dependencies(connect_tests armada_python point_arm_backend throwing_backend)

# Another vendor's DDS: Cyclone DDS with its own types from idl/ (idlc), in a process of its own.
find_package(CycloneDDS 0.10 CONFIG QUIET)
if(CycloneDDS_FOUND)
  enable_language(C)  # idlc writes C
  idlc_generate(TARGET armada_cyclone_types DEFAULT_EXTENSIBILITY final INCLUDES ${CMAKE_SOURCE_DIR}/idl
    FILES ${CMAKE_SOURCE_DIR}/idl/common.idl ${CMAKE_SOURCE_DIR}/idl/perception.idl ${CMAKE_SOURCE_DIR}/idl/detection.idl
          ${CMAKE_SOURCE_DIR}/idl/fleet.idl ${CMAKE_SOURCE_DIR}/idl/control.idl ${CMAKE_SOURCE_DIR}/idl/episode.idl
          ${CMAKE_SOURCE_DIR}/idl/health.idl ${CMAKE_SOURCE_DIR}/idl/sim.idl ${CMAKE_SOURCE_DIR}/idl/driver.idl)
  add_executable(cyclone_echo interop/cyclone_echo.cpp)
  target_link_libraries(cyclone_echo PRIVATE armada_cyclone_types CycloneDDS::ddsc)
  armada_add_test(interop_tests
    SOURCES interop/test_cyclone.cpp
    LIBS armada::dds armada::fleet nlohmann_json::nlohmann_json fmt::fmt)
  target_compile_definitions(interop_tests PRIVATE ARMADA_CYCLONE_ECHO="$<TARGET_FILE:cyclone_echo>")
  add_dependencies(interop_tests cyclone_echo)
else()
  message(WARNING "Cyclone DDS (cyclonedds-dev, cyclonedds-tools) not found: the interoperability tests are left out")
endif()

armada_add_test(robot_process_tests
  TIMEOUT 300
  SOURCES robot/test_robot_processes.cpp
  LIBS armada::robot armada::fleet armada::dds nlohmann_json::nlohmann_json fmt::fmt)

armada_add_test(mcap_tests
  SOURCES mcap/test_mcap.cpp record/test_foxglove_views.cpp
  LIBS armada::mcap armada::record nlohmann_json::nlohmann_json Eigen3::Eigen)

find_package(ZLIB REQUIRED)
armada_add_test(record_process_tests
  SOURCES record/test_record_processes.cpp record/test_recorded_session.cpp
  LIBS armada::mcap armada::dds armada::episode_store nlohmann_json::nlohmann_json fmt::fmt ZLIB::ZLIB
  TIMEOUT 300)

armada_add_test(operator_tests
  SOURCES operator/test_console_parts.cpp operator/test_judgement.cpp
  LIBS armada::operator_app armada::console armada::dds nlohmann_json::nlohmann_json)

# Tests that drive desktop tools: the console's window (Xvfb, xdotool for key
# presses) and the HTML report (chromium). AUTO builds them where the tools
# are (deploy/install-deps.sh installs them), ON requires the tools, OFF
# leaves the tests out.
set(ARMADA_DESKTOP_TESTS AUTO CACHE STRING "Tests that need Xvfb, xdotool and chromium: AUTO, ON or OFF")
set_property(CACHE ARMADA_DESKTOP_TESTS PROPERTY STRINGS AUTO ON OFF)
function(armada_find_desktop_tool var name)
  if(ARMADA_DESKTOP_TESTS STREQUAL "OFF")
    return()
  endif()
  find_program(${var} ${name})
  if(NOT ${var})
    if(ARMADA_DESKTOP_TESTS STREQUAL "ON")
      message(FATAL_ERROR "ARMADA_DESKTOP_TESTS=ON needs ${name}: deploy/install-deps.sh installs it")
    endif()
    message(STATUS "${name} not found: the tests that need it are not built (deploy/install-deps.sh installs it)")
  endif()
endfunction()
armada_find_desktop_tool(XVFB_EXECUTABLE Xvfb)
armada_find_desktop_tool(XDOTOOL_EXECUTABLE xdotool)
armada_find_desktop_tool(ARMADA_CHROMIUM chromium)

if(XVFB_EXECUTABLE AND XDOTOOL_EXECUTABLE)
  armada_add_test(operator_console_tests
    TIMEOUT 300
    SOURCES operator/test_operator_console.cpp
    LIBS armada::operator_app armada::episode_store armada::dds fmt::fmt)
  target_compile_definitions(operator_console_tests PRIVATE XVFB="${XVFB_EXECUTABLE}" XDOTOOL="${XDOTOOL_EXECUTABLE}")
  armada_add_test(sim_view_tests
    SOURCES sim/test_sim_view.cpp
    LIBS armada::sim)
  target_compile_definitions(sim_view_tests PRIVATE XVFB="${XVFB_EXECUTABLE}" XDOTOOL="${XDOTOOL_EXECUTABLE}")
endif()

armada_add_test(analysis_tests
  SOURCES analysis/test_analysis.cpp
  LIBS armada::analysis armada::recording armada::mcap armada::dds)
target_include_directories(analysis_tests PRIVATE analysis)

find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
armada_add_test(analyze_cli_tests
  SOURCES analysis/test_analyze_cli.cpp
  LIBS armada::messages armada::mcap armada::dds nlohmann_json::nlohmann_json)
target_include_directories(analyze_cli_tests PRIVATE analysis)

if(ARMADA_CHROMIUM)
  armada_add_test(report_render_tests
    SOURCES analysis/test_report_render.cpp
    LIBS armada::messages armada::mcap armada::dds ${OpenCV_LIBS})
  target_include_directories(report_render_tests PRIVATE analysis ${OpenCV_INCLUDE_DIRS})
  target_compile_definitions(report_render_tests PRIVATE ARMADA_CHROMIUM="${ARMADA_CHROMIUM}")
endif()

armada_add_test(export_tests
  SOURCES export/test_export.cpp
  LIBS armada::episode_store armada::recording armada::mcap armada::dds ${OpenCV_LIBS} nlohmann_json::nlohmann_json)
target_include_directories(export_tests PRIVATE ${OpenCV_INCLUDE_DIRS})

find_program(ARMADA_SYSTEMD_ANALYZE systemd-analyze REQUIRED)
armada_add_test(deploy_tests
  SOURCES deploy/test_deploy.cpp deploy/test_security.cpp deploy/test_multi_host.cpp
  LIBS armada::dds armada::episode_store nlohmann_json::nlohmann_json fmt::fmt
  TIMEOUT 300)
target_compile_definitions(deploy_tests PRIVATE
  ARMADA_BUILD_DIR="${CMAKE_BINARY_DIR}" ARMADA_SYSTEMD_ANALYZE="${ARMADA_SYSTEMD_ANALYZE}"
  ARMADA_PYTHON_MODULE="$<TARGET_FILE:armada_python>" ARMADA_CONSOLE_MODULE="$<TARGET_FILE:armada_console_module>" ARMADA_TORCH_MODULE="$<TARGET_FILE:armada_torch_module>"
  ARMADA_CPACK="${CMAKE_CPACK_COMMAND}" ARMADA_VERSION="${PROJECT_VERSION}"
  ARMADA_INSTALL_PREFIX="${CMAKE_INSTALL_PREFIX}" ARMADA_INSTALL_LIBDIR="${CMAKE_INSTALL_LIBDIR}"
  ARMADA_PYTHON_INSTALL_DIR="${ARMADA_PYTHON_INSTALL_DIR}")
add_dependencies(deploy_tests armada_python)

armada_add_test(demo_tests
  SOURCES demo/test_demo.cpp
  LIBS armada::episode_store armada::common armada::recording nlohmann_json::nlohmann_json ZLIB::ZLIB
  TIMEOUT 400)

armada_add_test(experiment_tests
  SOURCES
    experiment/test_detection_study.cpp
    experiment/test_post_training.cpp
    experiment/test_supervised_fleet.cpp
    experiment/test_adaptation_study.cpp
  LIBS armada::experiment armada::policy armada::exporter armada::zarr armada::episode_store armada::sim armada::dds ${OpenCV_LIBS} fmt::fmt
    nlohmann_json::nlohmann_json
  TIMEOUT 600)
target_include_directories(experiment_tests PRIVATE ${OpenCV_INCLUDE_DIRS})

armada_add_test(policy_tests
  SOURCES policy/test_zarr.cpp policy/test_policy.cpp policy/test_policy_cli.cpp
  LIBS armada::policy armada::zarr armada::sim)
target_compile_definitions(policy_tests PRIVATE ARMADA_DEBIAN_PYTHON="${DEBIAN_PYTHON}")
