cmake_minimum_required(VERSION 3.22)
project(armada VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# The libraries also go into the Python module and backend plugins.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(ARMADA_BUILD_TESTS "Build the Catch2 test suite" ON)
option(ARMADA_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(ARMADA_WERROR "Treat warnings as errors" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(ArmadaWarnings)
include(ArmadaLibrary)
include(ArmadaIdl)

find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)

# Where the executable finds config/ when run from the build tree.
set(ARMADA_SOURCE_CONFIG_DIR ${CMAKE_SOURCE_DIR}/config)
set(ARMADA_INSTALL_CONFIG_DIR ${CMAKE_INSTALL_FULL_DATADIR}/armada/config)
# The modules beside the executable (armada/common/companion.hpp), found from
# its own folder: the build tree keeps the installed layout.
set(ARMADA_MODULE_DIR ${CMAKE_INSTALL_LIBDIR}/armada)
file(RELATIVE_PATH ARMADA_MODULE_DIR_FROM_BIN ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR}/armada)
cmake_path(SET ARMADA_MODULE_BUILD_DIR NORMALIZE ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/${ARMADA_MODULE_DIR_FROM_BIN})
# A module is loaded only by the build that made it: the stamp names this build tree.
if(NOT ARMADA_BUILD_ID)
  string(RANDOM LENGTH 12 build_id)
  set(ARMADA_BUILD_ID ${build_id} CACHE INTERNAL "This build tree's id, in the modules' stamp")
endif()
set(ARMADA_MODULE_ABI
  "${PROJECT_VERSION}/${CMAKE_BUILD_TYPE}/${CMAKE_CXX_COMPILER_ID}-${CMAKE_CXX_COMPILER_VERSION}/${ARMADA_BUILD_ID}")

armada_add_idl_library(armada_msgs
  IDL_DIR ${CMAKE_SOURCE_DIR}/idl
  FILES common perception detection fleet control episode health sim driver)

add_subdirectory(src)

if(ARMADA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(ARMADA_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

include(ArmadaInstall)
include(ArmadaPackage)
