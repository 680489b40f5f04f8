# CTest cli_experiment_teeth_report: synthetic teeth written by `turnstyle synth teeth`, then
# `turnstyle experiment teeth --report` on them. -DCLI=turnstyle -DOUT=folder.
file(REMOVE_RECURSE ${OUT})
foreach(step "synth;teeth;-o;${OUT}/data" "experiment;teeth;--data;${OUT}/data;--quiet;--report;${OUT}/report")
  execute_process(COMMAND ${CLI} ${step} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "turnstyle ${step} failed (${rc}): ${err}")
  endif()
  message(STATUS "${out}")
endforeach()
