# posetree_isa_library(<name> ISA <isa> FLAGS <flag>... ENTRIES <symbol>... SOURCES <src>...
#                      INCLUDES <dir>... LINKS <target>...)
# Compiles SOURCES with FLAGS (e.g. -mavx2 -mfma) and POSETREE_ENCODER_ISA=<isa>, so their types
# and functions live in posetree::encoder::<isa>; links the objects into one relocatable object
# (ld -r) in which objcopy makes every symbol but ENTRIES local and dissolves the COMDAT groups;
# checks that with cmake/check_isa_object.sh (the build fails otherwise); and wraps the object as
# the static library <name>. So no Eigen instantiation or other inline function compiled with
# FLAGS can be picked by the linker for code built without them, nor the reverse: the known
# hazard of mixing -m flags with Eigen (differing alignment and inline code) cannot arise.
function(posetree_isa_library name)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "" "ISA" "FLAGS;ENTRIES;SOURCES;INCLUDES;LINKS")
  add_library(${name}_objects OBJECT ${ARG_SOURCES})
  target_include_directories(${name}_objects PRIVATE ${ARG_INCLUDES})
  target_link_libraries(${name}_objects PRIVATE ${ARG_LINKS})
  target_compile_definitions(${name}_objects PRIVATE POSETREE_ENCODER_ISA=${ARG_ISA})
  posetree_warnings(${name}_objects)
  # Hidden and not GNU-unique (a GCC binding; clang never uses it), so that objcopy may make
  # them local.
  target_compile_options(${name}_objects PRIVATE ${ARG_FLAGS} -fvisibility=hidden
                         -fvisibility-inlines-hidden $<$<CXX_COMPILER_ID:GNU>:-fno-gnu-unique>)
  set(merged ${CMAKE_CURRENT_BINARY_DIR}/${name}.merged.o)
  set(object ${CMAKE_CURRENT_BINARY_DIR}/${name}.o)
  set(keep "")
  foreach(entry IN LISTS ARG_ENTRIES)
    list(APPEND keep --keep-global-symbol=${entry})
  endforeach()
  set(check ${PROJECT_SOURCE_DIR}/cmake/check_isa_object.sh)
  add_custom_command(OUTPUT ${object}
    COMMAND ${CMAKE_LINKER} -r -o ${merged} $<TARGET_OBJECTS:${name}_objects>
    COMMAND ${CMAKE_OBJCOPY} ${keep} --remove-section=.group ${merged} ${object}
    COMMAND bash ${check} ${CMAKE_NM} ${CMAKE_READELF} ${object} ${ARG_ENTRIES}
    DEPENDS ${name}_objects $<TARGET_OBJECTS:${name}_objects> ${check}
    COMMAND_EXPAND_LISTS VERBATIM
    COMMENT "Linking ${name}.o: only ${ARG_ENTRIES} stay global")
  set_source_files_properties(${object} PROPERTIES EXTERNAL_OBJECT TRUE GENERATED TRUE)
  add_library(${name} STATIC ${object})
  set_target_properties(${name} PROPERTIES LINKER_LANGUAGE CXX)
  # The same check as a test, so that ctest shows it too.
  set_property(GLOBAL APPEND PROPERTY POSETREE_ISA_OBJECTS "${object}|${ARG_ENTRIES}")
endfunction()
