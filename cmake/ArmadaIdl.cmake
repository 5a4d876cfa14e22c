# armada_add_idl_library(<name> IDL_DIR <dir> FILES <stem>...)
#
# Runs fastddsgen at build time on <dir>/<stem>.idl into the build tree and
# compiles the generated type support into one static library <name>.
# Generated code is a build product: nothing of it lives in the source tree.
# Consumers include it as <armada/msg/<stem>PubSubTypes.h>.
find_program(FASTDDSGEN_EXECUTABLE fastddsgen REQUIRED)
set(ARMADA_IDL_RUNNER ${CMAKE_CURRENT_LIST_DIR}/run_fastddsgen.cmake)

function(armada_add_idl_library name)
  cmake_parse_arguments(ARG "" "IDL_DIR" "FILES" ${ARGN})
  set(include_root ${CMAKE_BINARY_DIR}/generated)
  set(out_dir ${include_root}/armada/msg)
  file(MAKE_DIRECTORY ${out_dir})

  set(all_idl)
  foreach(stem IN LISTS ARG_FILES)
    list(APPEND all_idl ${ARG_IDL_DIR}/${stem}.idl)
  endforeach()

  set(sources)
  foreach(stem IN LISTS ARG_FILES)
    set(outputs
      ${out_dir}/${stem}.h ${out_dir}/${stem}.cxx
      ${out_dir}/${stem}PubSubTypes.h ${out_dir}/${stem}PubSubTypes.cxx)
    # -cs: IDL identifiers are case sensitive. No -typeobject: it would make
    # Fast DDS 2.9.1 writers invisible to Cyclone DDS (see docs/topics.md).
    add_custom_command(
      OUTPUT ${outputs}
      COMMAND ${CMAKE_COMMAND}
              -DFASTDDSGEN=${FASTDDSGEN_EXECUTABLE} -DIDL_DIR=${ARG_IDL_DIR}
              -DIDL=${ARG_IDL_DIR}/${stem}.idl -DOUT_DIR=${out_dir}
              -P ${ARMADA_IDL_RUNNER}
      DEPENDS ${all_idl} ${ARMADA_IDL_RUNNER}
      COMMENT "fastddsgen ${stem}.idl"
      VERBATIM)
    list(APPEND sources ${out_dir}/${stem}.cxx ${out_dir}/${stem}PubSubTypes.cxx)
  endforeach()

  add_library(${name} STATIC ${sources})
  # Generated code is not ours to fix: compile it quietly, and mark its
  # headers as system headers so they do not trip our warnings.
  target_compile_options(${name} PRIVATE -w)
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${name} SYSTEM PUBLIC $<BUILD_INTERFACE:${include_root}>)
  target_include_directories(${name} PUBLIC $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  set_target_properties(${name} PROPERTIES EXPORT_NAME msgs)
  target_link_libraries(${name} PUBLIC fastcdr fastrtps)
  add_library(armada::msgs ALIAS ${name})
endfunction()
