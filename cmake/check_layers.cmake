# Fails when an include in the core runs up a layer (or sideways, between sibling layers).
#   cmake -DLIB_DIR=lib "-DLAYERS=base mesh spectral shape,reeb decide store pipeline" -P check_layers.cmake
# LAYERS (separated by spaces or semicolons) lists the core's layers lowest first (lib/CMakeLists.txt: TURNSTYLE_CORE_LAYERS);
# names joined by commas are siblings of one rank. Every module lives in a layer folder:
# headers in LIB_DIR/include/turnstyle/LAYER/, sources and private headers in LIB_DIR/src/LAYER/.
# A file of layer A may include "turnstyle/B/x.h" only when B is A or a layer of a lower rank,
# and a private header ("x.h") only from its own folder. Any other "turnstyle/..." include (an
# adapter's, the bridge's, the synthetic generators') is refused: the core sees none of them.
if(NOT LIB_DIR OR NOT LAYERS)
  message(FATAL_ERROR "usage: cmake -DLIB_DIR=DIR -DLAYERS=LIST -P check_layers.cmake")
endif()

string(REPLACE " " ";" LAYERS "${LAYERS}")
set(rank 0)
set(known "")
foreach(group IN LISTS LAYERS)
  string(REPLACE "," ";" names "${group}")
  foreach(name IN LISTS names)
    set(rank_of_${name} ${rank})
    list(APPEND known ${name})
  endforeach()
  math(EXPR rank "${rank} + 1")
endforeach()

set(problems "")
set(checked 0)
# Files outside every layer folder.
file(GLOB loose "${LIB_DIR}/include/turnstyle/*.h" "${LIB_DIR}/src/*.cpp" "${LIB_DIR}/src/*.h")
foreach(f IN LISTS loose)
  list(APPEND problems "${f}: not in a layer folder")
endforeach()

foreach(layer IN LISTS known)
  file(GLOB files "${LIB_DIR}/include/turnstyle/${layer}/*.h" "${LIB_DIR}/src/${layer}/*.cpp" "${LIB_DIR}/src/${layer}/*.h")
  foreach(f IN LISTS files)
    math(EXPR checked "${checked} + 1")
    get_filename_component(own_dir "${f}" DIRECTORY)
    file(STRINGS "${f}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
    foreach(line IN LISTS lines)
      string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*\"([^\"]*)\".*$" "\\1" target "${line}")
      if(target MATCHES "^turnstyle/([^/]+)/[^/]+$")
        set(to "${CMAKE_MATCH_1}")
        if(NOT DEFINED rank_of_${to})
          list(APPEND problems "${f}: includes \"${target}\", which is not a core layer")
        elseif(NOT to STREQUAL layer AND NOT rank_of_${to} LESS rank_of_${layer})
          list(APPEND problems "${f}: layer ${layer} includes \"${target}\" of layer ${to}, which is not below it")
        endif()
      elseif(target MATCHES "/")
        list(APPEND problems "${f}: includes \"${target}\"; the core includes \"turnstyle/LAYER/module.h\" or a private header of its own folder")
      elseif(NOT EXISTS "${own_dir}/${target}")
        list(APPEND problems "${f}: includes \"${target}\", which is not in its own folder")
      endif()
    endforeach()
  endforeach()
endforeach()

if(checked EQUAL 0)
  message(FATAL_ERROR "no core files found under ${LIB_DIR}")
endif()
if(problems)
  list(JOIN problems "\n  " text)
  message(FATAL_ERROR "includes that do not point down a layer:\n  ${text}")
endif()
message(STATUS "${checked} core files: every include points down a layer")
