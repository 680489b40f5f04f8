# The turnstyle command-line program.
find_package(nlohmann_json 3.9 REQUIRED)
add_executable(turnstyle_cli
  cli/analyze.cpp
  cli/classify.cpp
  cli/cli.cpp
  cli/demo.cpp
  cli/experiment_teeth.cpp
  cli/experiments.cpp
  cli/info.cpp
  cli/library.cpp
  cli/main.cpp
  cli/outline_svg.cpp
  cli/replace.cpp
  cli/replay.cpp
  cli/report.cpp
  cli/serve.cpp
  cli/sort.cpp
  cli/synth.cpp
  cli/train.cpp
)
set_target_properties(turnstyle_cli PROPERTIES OUTPUT_NAME turnstyle)
target_link_libraries(turnstyle_cli PRIVATE turnstyle_bridge turnstyle_io turnstyle_store turnstyle_json turnstyle_synth turnstyle nlohmann_json::nlohmann_json turnstyle_flags)
install(TARGETS turnstyle_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TURNSTYLE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
