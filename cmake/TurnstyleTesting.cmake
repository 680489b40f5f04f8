# turnstyle_output_test(NAME REGEX [EXIT CODE] COMMAND ARGS...): a CTest that checks the
# command's exit code (0 unless EXIT is given) and that its output matches REGEX
# (cmake/expect_output.cmake). Use it wherever a test reads the text: a plain
# PASS_REGULAR_EXPRESSION ignores the exit code. A first argument naming an executable target
# runs that target's file, as in add_test. An argument may not hold a semicolon (CMake would split
# it into two).
function(turnstyle_output_test name regex)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "EXIT" "COMMAND")
  if(NOT arg_COMMAND)
    message(FATAL_ERROR "turnstyle_output_test(${name}): no COMMAND")
  endif()
  if(NOT DEFINED arg_EXIT)
    set(arg_EXIT 0)
  endif()
  list(GET arg_COMMAND 0 program)
  if(TARGET ${program})
    list(REMOVE_AT arg_COMMAND 0)
    list(PREPEND arg_COMMAND "$<TARGET_FILE:${program}>")
  endif()
  set(regex_file ${CMAKE_CURRENT_BINARY_DIR}/expected_output/${name}.regex)
  file(WRITE ${regex_file} "${regex}")
  add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} -DREGEX_FILE=${regex_file} -DEXIT=${arg_EXIT}
    -P ${PROJECT_SOURCE_DIR}/cmake/expect_output.cmake -- ${arg_COMMAND})
endfunction()
