# The viewer: posetree-web (gateway/) and the browser code it serves (viewer/).
add_subdirectory(gateway)
add_subdirectory(viewer)
