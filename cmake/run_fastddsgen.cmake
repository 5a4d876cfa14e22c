# Runs fastddsgen on one IDL file; prints its output only when it fails, so
# that a broken IDL shows the generator's error instead of a missing file.
execute_process(
  COMMAND ${FASTDDSGEN} -cs -replace -I ${IDL_DIR} -d ${OUT_DIR} ${IDL}
  RESULT_VARIABLE result
  OUTPUT_VARIABLE output
  ERROR_VARIABLE output)
# fastddsgen 2.3.0 can exit 0 after a parse error; the missing output tells.
get_filename_component(stem ${IDL} NAME_WE)
if(NOT result EQUAL 0 OR NOT EXISTS ${OUT_DIR}/${stem}PubSubTypes.cxx OR output MATCHES "error:")
  file(REMOVE ${OUT_DIR}/${stem}.cxx ${OUT_DIR}/${stem}PubSubTypes.cxx)
  message(FATAL_ERROR "fastddsgen failed on ${IDL}:\n${output}")
endif()
