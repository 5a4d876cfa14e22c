# `import armada` (docs/connect-your-robot.md): a pybind11 module over the
# dds and messages libraries, for policy processes and arm drivers written in
# Python. Built for Debian's python3 (/usr/bin/python3, whose numpy, torch and
# opencv come from python3-* packages).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG REQUIRED)

# NO_EXTRAS: no link-time optimisation, which would double the link time for nothing measurable.
pybind11_add_module(armada_python MODULE NO_EXTRAS source/module.cpp)
set_target_properties(armada_python PROPERTIES
  OUTPUT_NAME armada
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(armada_python PRIVATE armada::dds armada::messages armada::common fmt::fmt)
target_compile_definitions(armada_python PRIVATE ARMADA_VERSION="${PROJECT_VERSION}")
armada_set_warnings(armada_python)

# Where tests find the module and the interpreter it was built for.
set(ARMADA_PYTHON_EXECUTABLE ${Python_EXECUTABLE} CACHE INTERNAL "")
set(ARMADA_PYTHON_MODULE_DIR ${CMAKE_BINARY_DIR}/python CACHE INTERNAL "")
# Where an install puts it: Debian's python3 reads packages' modules from /usr/lib/python3/dist-packages and
# a local install's from <prefix>/lib/python3.X/dist-packages.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(ARMADA_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE INTERNAL "")
else()
  set(ARMADA_PYTHON_INSTALL_DIR lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages CACHE INTERNAL "")
endif()
