# Warnings as errors on our own targets only, never through the global CMAKE_CXX_FLAGS.
function(posetree_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow -Werror)
endfunction()
