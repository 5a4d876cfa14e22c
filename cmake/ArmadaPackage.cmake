# Debian packages by role, from a build tree (`cmake --build build --target
# package`, or cpack; docs/deploy.md):
#   armada           a robot PC and the site server: the executable and its
#                    configuration, the systemd units, `import armada`; no
#                    LibTorch, window toolkit, compiler or test tool
#   armada-torch     the learned policy in process (TorchScript policies,
#                    training, the simulated fleet's policy): LibTorch's module
#   armada-operator  an operator workstation: the window apps' module
#   armada-dev       building drivers, policies and backend plugins against
#                    armada (find_package(armada))
# A package's Depends are install-deps.sh's sets, which deploy_tests check
# against what the executable and the modules load.
set(ARMADA_INSTALL_DEPS ${CMAKE_SOURCE_DIR}/deploy/install-deps.sh)
function(armada_deb_depends set out)
  execute_process(COMMAND bash ${ARMADA_INSTALL_DEPS} --list ${set} OUTPUT_VARIABLE packages
    RESULT_VARIABLE failed OUTPUT_STRIP_TRAILING_WHITESPACE)
  if(failed)
    message(FATAL_ERROR "install-deps.sh --list ${set} failed")
  endif()
  string(REPLACE "\n" ", " packages "${packages}")
  set(${out} "${packages}" PARENT_SCOPE)
endfunction()
# Re-run CMake when a set changes.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${ARMADA_INSTALL_DEPS})

set(this_armada "armada (= ${PROJECT_VERSION})")
armada_deb_depends(runtime runtime_depends)
armada_deb_depends(torch-only torch_depends)
armada_deb_depends(operator-only operator_depends)
armada_deb_depends(dev-only dev_depends)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME armada)
set(CPACK_PACKAGE_VENDOR "armada developers")
set(CPACK_PACKAGE_CONTACT "armada developers <armada@localhost>")
set(CPACK_RESOURCE_FILE_LICENSE ${CMAKE_SOURCE_DIR}/LICENSE)
# The packages install where this build would (the executable's configuration fallback, the units'
# paths and the modules' folder are this prefix's): distribution packages want -DCMAKE_INSTALL_PREFIX=/usr.
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
if(NOT CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  message(STATUS "Debian packages (target package) install under ${CMAKE_INSTALL_PREFIX}; "
                 "configure with -DCMAKE_INSTALL_PREFIX=/usr for packages under /usr")
endif()
# Packaging, like cmake --install, takes what was built and builds nothing (a test makes the packages).
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)
set(CPACK_STRIP_FILES ON)
set(CPACK_COMPONENTS_ALL runtime torch operator dev)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_COMPRESSION_TYPE gzip)  # xz takes minutes on the executable

set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME armada)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_DEPENDS "${runtime_depends}")
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SUGGESTS "armada-torch, armada-operator")
set(CPACK_DEBIAN_RUNTIME_DESCRIPTION "ARMADA fleet services: FLOAT failure detection, dispatch, robot nodes, recording
The armada executable (robot nodes, the FLOAT service, the dispatcher, the
recorder, analysis and export, the simulated fleet), its QoS profiles and
configuration, systemd units for robot PCs and the site server, and the
Python module for policy and arm-driver processes.")
set(ARMADA_CONFIG_SHARE ${CMAKE_INSTALL_FULL_DATADIR}/armada/config)
configure_file(${CMAKE_SOURCE_DIR}/deploy/debian/postinst.in ${CMAKE_BINARY_DIR}/debian/postinst @ONLY)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_CONTROL_EXTRA
  ${CMAKE_BINARY_DIR}/debian/postinst ${CMAKE_SOURCE_DIR}/deploy/debian/prerm
  ${CMAKE_SOURCE_DIR}/deploy/debian/postrm)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_CONTROL_STRICT_PERMISSION ON)

set(CPACK_DEBIAN_TORCH_PACKAGE_NAME armada-torch)
set(CPACK_DEBIAN_TORCH_PACKAGE_DEPENDS "${this_armada}, ${torch_depends}")
set(CPACK_DEBIAN_TORCH_DESCRIPTION "ARMADA learned policy engine: LibTorch in process
The module armada loads for the learned visuomotor policy: TorchScript
policies on a robot (policy.kind: torchscript), training and post-training
(`armada policy train`, `armada experiment`), and the simulated fleet's
policy in `armada demo`.")

set(CPACK_DEBIAN_OPERATOR_PACKAGE_NAME armada-operator)
set(CPACK_DEBIAN_OPERATOR_PACKAGE_DEPENDS "${this_armada}, ${operator_depends}")
set(CPACK_DEBIAN_OPERATOR_DESCRIPTION "ARMADA operator workstation: the console window and sim view
The window apps armada loads for `armada operator` (the fleet view,
takeover with a keyboard, SpaceMouse or haptic device, verdicts) and
`armada sim view`.")

set(CPACK_DEBIAN_DEV_PACKAGE_NAME armada-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS "${this_armada}, ${dev_depends}")
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
set(CPACK_DEBIAN_DEV_DESCRIPTION "ARMADA development files: build drivers, policies and backend plugins
Headers, static libraries and the CMake package (find_package(armada)) for
C++ arm drivers, policy processes and robot backend plugins, and armada's
IDL files for another DDS vendor's code generator.")

include(CPack)
