# The operator's side: the workstation console (fleet model, rendering,
# teleoperation devices, the window) and the simulated operator.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs highgui)
find_package(PkgConfig REQUIRED)
find_path(SPNAV_INCLUDE_DIR spnav.h REQUIRED)
find_library(SPNAV_LIBRARY spnav REQUIRED)
# Force Dimension's DHD SDK is not in Debian: the backend is built only where it is installed.
find_path(DHD_INCLUDE_DIR dhdc.h)
find_library(DHD_LIBRARY dhd)

armada_add_library(operator_app
  SOURCES
    source/console_render.cpp
    source/fleet_model.cpp
    source/operator_console.cpp
    source/judgement.cpp
    source/recovery.cpp
    source/reviewer.cpp
    source/simulated_operator.cpp
    source/supervisor.cpp
    source/teleop_device.cpp
  PUBLIC armada::common armada::config armada::msgs armada::sim ${OpenCV_LIBS}
  PRIVATE armada::messages armada::sim_bridge armada::fleet armada::dds ${SPNAV_LIBRARY} spdlog::spdlog fmt::fmt
    Threads::Threads)
target_include_directories(armada_operator_app PRIVATE ${OpenCV_INCLUDE_DIRS} ${SPNAV_INCLUDE_DIR})
if(DHD_INCLUDE_DIR AND DHD_LIBRARY)
  message(STATUS "Force Dimension SDK found: the force_dimension teleop device is built")
  target_compile_definitions(armada_operator_app PRIVATE ARMADA_HAVE_DHD)
  target_include_directories(armada_operator_app PRIVATE ${DHD_INCLUDE_DIR})
  target_link_libraries(armada_operator_app PRIVATE ${DHD_LIBRARY})
endif()
