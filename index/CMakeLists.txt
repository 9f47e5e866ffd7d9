# The offline pipeline, one library per stage; links point one way:
#   core <- import, abstraction, tree, format, encoder <- build (the whole job), eval;
#   abstraction, tree <- hierarchy (exemplars clustered again, a tree per group).
# Each stage keeps its public headers in <stage>/include/posetree/<stage>/ and its private ones in
# <stage>/src/. The daemon links core, format, abstraction and the encoder runtime only.
add_subdirectory(core)
add_subdirectory(import)
add_subdirectory(abstraction)
add_subdirectory(tree)
add_subdirectory(hierarchy)
add_subdirectory(encoder)
add_subdirectory(format)
add_subdirectory(eval)
add_subdirectory(build)
if(POSETREE_WITH_MPI)
  add_subdirectory(distributed)  # abstraction's collectives over MPI: posetree-build only
endif()
