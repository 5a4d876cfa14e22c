# armada_add_library(<name> SOURCES <file>... [PUBLIC <dep>...] [PRIVATE <dep>...])
#
# One library per concern, laid out the same way: the static library
# armada_<name> and its alias armada::<name>, public headers under include/
# (included as "armada/<name>/..."), sources and internal headers under
# source/, linked PUBLIC and PRIVATE as given, with the project's warnings.
function(armada_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(armada_${name} STATIC ${ARG_SOURCES})
  add_library(armada::${name} ALIAS armada_${name})
  target_include_directories(armada_${name}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE source)
  set_target_properties(armada_${name} PROPERTIES EXPORT_NAME ${name})  # armada::<name> when installed too
  target_link_libraries(armada_${name} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
  armada_set_warnings(armada_${name})
endfunction()

# armada_add_module(<name> SOURCES <file>... LIBS <dep>... COMPONENT <component>)
#
# A module the executable loads on first use (armada/common/companion.hpp):
# the shared object armada-<name>.so, target armada_<name>_module, built into
# and installed at the modules' folder (ARMADA_MODULE_DIR, the same place
# relative to bin/ in the build tree as installed), in the given install
# component. Only its entry is exported (hidden visibility, and the static
# libraries inside excluded): what it links stays its own, and a symbol it
# lacks fails the link, not the load.
function(armada_add_module name)
  cmake_parse_arguments(ARG "" "COMPONENT" "SOURCES;LIBS" ${ARGN})
  add_library(armada_${name}_module MODULE ${ARG_SOURCES})
  target_link_libraries(armada_${name}_module PRIVATE ${ARG_LIBS})
  target_link_options(armada_${name}_module PRIVATE -Wl,--exclude-libs,ALL -Wl,--no-undefined)
  set_target_properties(armada_${name}_module PROPERTIES
    OUTPUT_NAME armada-${name} PREFIX "" CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
    LIBRARY_OUTPUT_DIRECTORY ${ARMADA_MODULE_BUILD_DIR})
  armada_set_warnings(armada_${name}_module)
  install(TARGETS armada_${name}_module LIBRARY DESTINATION ${ARMADA_MODULE_DIR} COMPONENT ${ARG_COMPONENT})
endfunction()
