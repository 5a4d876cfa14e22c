# The window apps: the operator console (the window, the teleoperation
# devices) and `armada sim view`. armada_console holds them for the tests;
# the armada-console module wraps it for the executable, which loads it only
# when a window is asked for (module.hpp), so nothing else needs highgui.
find_package(OpenCV REQUIRED COMPONENTS core imgproc highgui)
find_path(SPNAV_INCLUDE_DIR spnav.h REQUIRED)
find_library(SPNAV_LIBRARY spnav REQUIRED)
# Force Dimension's DHD SDK is not in Debian: the device is built only where it is installed.
find_path(DHD_INCLUDE_DIR dhdc.h)
find_library(DHD_LIBRARY dhd)

# The interface the executable and the module share.
add_library(armada_console_api INTERFACE)
add_library(armada::console_api ALIAS armada_console_api)
target_include_directories(armada_console_api INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armada_console_api INTERFACE armada::common armada::config armada::sim)

armada_add_library(console
  SOURCES
    source/operator_console.cpp
    source/sim_view.cpp
    source/teleop_device.cpp
  PUBLIC armada::console_api armada::operator_app
  PRIVATE armada::dds armada::fleet ${OpenCV_LIBS} ${SPNAV_LIBRARY} spdlog::spdlog fmt::fmt Threads::Threads)
target_include_directories(armada_console PRIVATE ${OpenCV_INCLUDE_DIRS} ${SPNAV_INCLUDE_DIR})
if(DHD_INCLUDE_DIR AND DHD_LIBRARY)
  message(STATUS "Force Dimension SDK found: the force_dimension teleop device is built")
  target_compile_definitions(armada_console PRIVATE ARMADA_HAVE_DHD)
  target_include_directories(armada_console PRIVATE ${DHD_INCLUDE_DIR})
  target_link_libraries(armada_console PRIVATE ${DHD_LIBRARY})
endif()

armada_add_module(console SOURCES source/module.cpp LIBS armada::console spdlog::spdlog COMPONENT operator)
