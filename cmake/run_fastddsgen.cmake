# Runs fastddsgen on one IDL file; prints its output only when it fails, so
# that a broken IDL shows the generator's error instead of a missing file.
# -t: fastddsgen's preprocessor output goes to the build tree, not to a shared
# /tmp/<name>.idl.cc that another user's or another checkout's build may own.
get_filename_component(stem ${IDL} NAME_WE)
set(temp_dir ${OUT_DIR}/.fastddsgen-tmp/${stem})
file(MAKE_DIRECTORY ${temp_dir})
execute_process(
  COMMAND ${FASTDDSGEN} -cs -replace -t ${temp_dir} -I ${IDL_DIR} -d ${OUT_DIR} ${IDL}
  RESULT_VARIABLE result
  OUTPUT_VARIABLE output
  ERROR_VARIABLE output)
# fastddsgen 2.3.0 can exit 0 after a parse error; the missing output tells.
if(NOT result EQUAL 0 OR NOT EXISTS ${OUT_DIR}/${stem}PubSubTypes.cxx OR output MATCHES "error:")
  file(REMOVE ${OUT_DIR}/${stem}.cxx ${OUT_DIR}/${stem}PubSubTypes.cxx)
  message(FATAL_ERROR "fastddsgen failed on ${IDL}:\n${output}")
endif()
