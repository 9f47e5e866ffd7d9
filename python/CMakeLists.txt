# The Python client: python/posetree/*.py, with posetree/protocol/ generated from
# protocol/posetree.fbs by `flatc --python` into build/python/ (never committed). Run it from the
# build with PYTHONPATH=build/python; `cmake --install` puts the package in
# POSETREE_PYTHON_INSTALL_DIR (under the prefix).
find_package(FlatBuffers REQUIRED)  # flatc (imported targets are per folder)
set(POSETREE_PYTHON_SOURCES __init__.py client.py curve_keys.py errors.py wire.py)
set(POSETREE_PYTHON_OUT ${CMAKE_CURRENT_BINARY_DIR})
set(POSETREE_PYTHON_STAMP ${POSETREE_PYTHON_OUT}/posetree/.generated)
list(TRANSFORM POSETREE_PYTHON_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/posetree/
     OUTPUT_VARIABLE sources)
# flatc writes an empty posetree/__init__.py for the namespace: ours is copied over it after.
add_custom_command(
  OUTPUT ${POSETREE_PYTHON_STAMP}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${POSETREE_PYTHON_OUT}/posetree
  COMMAND flatbuffers::flatc --python -o ${POSETREE_PYTHON_OUT} ${PROJECT_SOURCE_DIR}/protocol/posetree.fbs
  COMMAND ${CMAKE_COMMAND} -E copy ${sources} ${POSETREE_PYTHON_OUT}/posetree/
  COMMAND ${CMAKE_COMMAND} -E touch ${POSETREE_PYTHON_STAMP}
  DEPENDS ${PROJECT_SOURCE_DIR}/protocol/posetree.fbs ${sources}
  COMMENT "flatc --python: the Python client's posetree.protocol")
add_custom_target(posetree_python ALL DEPENDS ${POSETREE_PYTHON_STAMP})

# Debian's python3 (python3-zmq, python3-flatbuffers, python3-numpy, python3-pytest), not
# whatever python3 comes first on PATH.
find_program(POSETREE_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT POSETREE_PYTHON)
  find_program(POSETREE_PYTHON NAMES python3)
endif()
set(python_version 3)
if(POSETREE_PYTHON)
  execute_process(COMMAND ${POSETREE_PYTHON} -c
                  "import sys; print('%d.%d' % sys.version_info[:2])"
                  OUTPUT_VARIABLE python_version OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
# Debian's python3 reads /usr/lib/python3/dist-packages and /usr/local/lib/python3.X/dist-packages.
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(default_dir lib/python3/dist-packages)
else()
  set(default_dir lib/python${python_version}/dist-packages)
endif()
set(POSETREE_PYTHON_INSTALL_DIR ${default_dir} CACHE STRING
    "Where `cmake --install` puts the Python package posetree (relative: under the prefix)")
install(DIRECTORY ${POSETREE_PYTHON_OUT}/posetree DESTINATION ${POSETREE_PYTHON_INSTALL_DIR}
        PATTERN "__pycache__" EXCLUDE PATTERN ".generated" EXCLUDE)
