# POSETREE_SANITIZE builds every target (ours and the tests) with ASan and UBSan.
if(POSETREE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
# POSETREE_FUZZ instruments every library for libFuzzer too: coverage of the readers' own code
# guides it, and ASan checks that code, not only the fuzz target's file. UBSan aborts, so that
# libFuzzer counts undefined behaviour as a crash.
if(POSETREE_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
