# The message vocabulary: what every process says about the IDL types the
# same way (which episode a sample is of, the verdicts' names and rules) and
# the IDL text itself, embedded at build time (the recordings' schemas).
# Camera frames coded and decoded. Below DDS: the types only, no participant.
file(GLOB ARMADA_IDL_FILES ${CMAKE_SOURCE_DIR}/idl/*.idl)
set(idl_text ${CMAKE_CURRENT_BINARY_DIR}/idl_text.cpp)
add_custom_command(
  OUTPUT ${idl_text}
  COMMAND ${CMAKE_COMMAND} -DIDL_DIR=${CMAKE_SOURCE_DIR}/idl -DOUT=${idl_text} -P ${CMAKE_SOURCE_DIR}/cmake/embed_idl.cmake
  DEPENDS ${ARMADA_IDL_FILES} ${CMAKE_SOURCE_DIR}/cmake/embed_idl.cmake
  COMMENT "embedding idl/*.idl for MCAP schemas"
  VERBATIM)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
armada_add_library(messages
  SOURCES source/episodes.cpp source/images.cpp source/schemas.cpp ${idl_text}
  PUBLIC armada::msgs armada::common ${OpenCV_LIBS}
  PRIVATE fmt::fmt)
target_include_directories(armada_messages SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
