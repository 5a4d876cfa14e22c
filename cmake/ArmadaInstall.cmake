# What `cmake --install` puts beside the executable for building against
# armada (docs/connect-your-robot.md): the libraries a C++ driver or policy
# process links (common, msgs, dds, messages), the backend plugin API
# (headers only), their headers and the generated IDL headers, the IDL files
# (another vendor's code generator reads them), the Python module, and the
# CMake package: find_package(armada) gives armada::common, armada::msgs,
# armada::dds, armada::messages and armada::backend_api.
include(CMakePackageConfigHelpers)

set(ARMADA_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/armada)

install(TARGETS armada_common armada_msgs armada_dds armada_messages armada_backend_api
  EXPORT armadaTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(component common dds messages)
  install(DIRECTORY ${CMAKE_SOURCE_DIR}/src/${component}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endforeach()
install(FILES ${CMAKE_SOURCE_DIR}/src/robot/include/armada/robot/backend.hpp
              ${CMAKE_SOURCE_DIR}/src/robot/include/armada/robot/backend_plugin.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/armada/robot)
install(DIRECTORY ${CMAKE_BINARY_DIR}/generated/armada/msg/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/armada/msg
  FILES_MATCHING PATTERN "*.h")
install(DIRECTORY ${CMAKE_SOURCE_DIR}/idl/ DESTINATION ${CMAKE_INSTALL_DATADIR}/armada/idl)
if(TARGET armada_python)
  # Debian's python3 path, whatever the library directory is.
  install(TARGETS armada_python LIBRARY DESTINATION lib/python3/dist-packages)
endif()

install(EXPORT armadaTargets NAMESPACE armada:: FILE armadaTargets.cmake DESTINATION ${ARMADA_CMAKE_DIR})
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/armadaConfig.cmake.in
  ${CMAKE_BINARY_DIR}/armadaConfig.cmake INSTALL_DESTINATION ${ARMADA_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/armadaConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/armadaConfig.cmake ${CMAKE_BINARY_DIR}/armadaConfigVersion.cmake
  DESTINATION ${ARMADA_CMAKE_DIR})
