# POSETREE_SANITIZE builds every target (ours and the tests) with ASan and UBSan.
if(POSETREE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
