# What `cmake --install` writes, in the three components the Debian
# packages are made of (cmake/ArmadaPackage.cmake):
#   runtime   the executable, the shared configuration, the systemd units and
#             user, the Python module, the documentation and examples
#   operator  the window apps' module (src/console), its desktop entry
#   dev       for building against armada (docs/connect-your-robot.md): the
#             libraries a C++ driver or policy process links (common, msgs,
#             dds, messages), the backend plugin API (headers only), their
#             headers and the generated IDL headers, the IDL files (another
#             vendor's code generator reads them) and the CMake package:
#             find_package(armada) gives armada::common, armada::msgs,
#             armada::dds, armada::messages and armada::backend_api.
include(CMakePackageConfigHelpers)

install(DIRECTORY ${CMAKE_SOURCE_DIR}/config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/armada/config COMPONENT runtime)
# The units with this installation's executable and documentation (deploy/systemd names /usr's, as
# deploy/install.sh rewrites them too); the site's /etc/armada and /var/lib/armada stay where they are.
file(GLOB ARMADA_UNITS ${CMAKE_SOURCE_DIR}/deploy/systemd/*.service ${CMAKE_SOURCE_DIR}/deploy/systemd/*.target)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${ARMADA_UNITS})
foreach(unit ${ARMADA_UNITS})
  get_filename_component(name ${unit} NAME)
  file(READ ${unit} text)
  string(REPLACE "/usr/bin/armada" "${CMAKE_INSTALL_FULL_BINDIR}/armada" text "${text}")
  string(REPLACE "/usr/share/doc/armada" "${CMAKE_INSTALL_FULL_DOCDIR}" text "${text}")
  file(CONFIGURE OUTPUT ${CMAKE_BINARY_DIR}/systemd/${name} CONTENT "${text}" @ONLY)  # writes only a change
  install(FILES ${CMAKE_BINARY_DIR}/systemd/${name} DESTINATION lib/systemd/system COMPONENT runtime)
endforeach()
install(FILES ${CMAKE_SOURCE_DIR}/deploy/systemd/armada.sysusers DESTINATION lib/sysusers.d RENAME armada.conf
  COMPONENT runtime)
file(GLOB ARMADA_DOCS ${CMAKE_SOURCE_DIR}/docs/*.md)
install(FILES ${CMAKE_SOURCE_DIR}/README.md ${CMAKE_SOURCE_DIR}/LICENSE ${ARMADA_DOCS}
  DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/examples/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples COMPONENT runtime)
install(FILES ${CMAKE_SOURCE_DIR}/deploy/desktop/armada-operator.desktop
  DESTINATION ${CMAKE_INSTALL_DATADIR}/applications COMPONENT operator)

set(ARMADA_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/armada)

install(TARGETS armada_common armada_msgs armada_dds armada_messages armada_backend_api
  EXPORT armadaTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
foreach(component common dds messages)
  install(DIRECTORY ${CMAKE_SOURCE_DIR}/src/${component}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev)
endforeach()
install(FILES ${CMAKE_SOURCE_DIR}/src/robot/include/armada/robot/backend.hpp
              ${CMAKE_SOURCE_DIR}/src/robot/include/armada/robot/backend_plugin.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/armada/robot COMPONENT dev)
install(DIRECTORY ${CMAKE_BINARY_DIR}/generated/armada/msg/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/armada/msg
  COMPONENT dev FILES_MATCHING PATTERN "*.h")
install(DIRECTORY ${CMAKE_SOURCE_DIR}/idl/ DESTINATION ${CMAKE_INSTALL_DATADIR}/armada/idl COMPONENT dev)
if(TARGET armada_python)
  install(TARGETS armada_python LIBRARY DESTINATION ${ARMADA_PYTHON_INSTALL_DIR} COMPONENT runtime)
endif()

install(EXPORT armadaTargets NAMESPACE armada:: FILE armadaTargets.cmake DESTINATION ${ARMADA_CMAKE_DIR} COMPONENT dev)
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/armadaConfig.cmake.in
  ${CMAKE_BINARY_DIR}/armadaConfig.cmake INSTALL_DESTINATION ${ARMADA_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/armadaConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/armadaConfig.cmake ${CMAKE_BINARY_DIR}/armadaConfigVersion.cmake
  DESTINATION ${ARMADA_CMAKE_DIR} COMPONENT dev)
