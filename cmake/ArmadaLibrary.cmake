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
