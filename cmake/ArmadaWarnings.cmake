# armada_set_warnings(<target>): the warning set every first-party target builds with.
function(armada_set_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wold-style-cast
    -Wcast-align -Woverloaded-virtual -Wnull-dereference -Wdouble-promotion
    -Wimplicit-fallthrough -Wformat=2)
  if(ARMADA_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
