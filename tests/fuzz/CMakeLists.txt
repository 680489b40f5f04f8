# Fuzz targets. Each is built twice:
#  - always, as NAME_replay with a plain main (g++), run by CTest over the fixtures, the
#    malformed corpus and the committed regressions/NAME/ inputs;
#  - with TURNSTYLE_BUILD_FUZZERS=ON and clang, as a libFuzzer binary NAME (see .ci/run).
set(FUZZ_TARGETS fuzz_gltf fuzz_draco fuzz_gltf_draco fuzz_text_formats fuzz_blobs)
set(FUZZ_SEEDS ${PROJECT_SOURCE_DIR}/tests/fixtures ${PROJECT_SOURCE_DIR}/tests/malformed)  # fixtures/ holds google/draco's files

if(TARGET turnstyle_bridge)
  list(APPEND FUZZ_TARGETS fuzz_frames fuzz_journal fuzz_usb_stream)
endif()
# FuzzedDataProvider is header-only; the g++ replay builds see it alone through a link (all of
# clang's include tree would shadow the C library's headers).
file(GLOB fdp_dirs /usr/lib/llvm-*/lib/clang/*/include)
find_path(FUZZED_DATA_PROVIDER_DIR fuzzer/FuzzedDataProvider.h PATHS ${fdp_dirs} REQUIRED)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/fdp/fuzzer)
file(CREATE_LINK ${FUZZED_DATA_PROVIDER_DIR}/fuzzer/FuzzedDataProvider.h
     ${CMAKE_CURRENT_BINARY_DIR}/fdp/fuzzer/FuzzedDataProvider.h SYMBOLIC)

foreach(t IN LISTS FUZZ_TARGETS)
  set(libs turnstyle_io turnstyle turnstyle_flags)
  if(t MATCHES "^fuzz_(frames|journal|usb_stream)$")
    list(PREPEND libs turnstyle_bridge)
  endif()
  if(t STREQUAL "fuzz_blobs")
    list(PREPEND libs turnstyle_store)
  endif()
  add_executable(${t}_replay ${t}.cpp fuzz_replay_main.cpp)
  target_link_libraries(${t}_replay PRIVATE ${libs})
  target_include_directories(${t}_replay SYSTEM PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/fdp)
  add_test(NAME ${t}_replay COMMAND ${t}_replay ${FUZZ_SEEDS} ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${t}
           ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
  set_tests_properties(${t}_replay PROPERTIES ENVIRONMENT "ASAN_OPTIONS=allocator_may_return_null=1")
  if(TURNSTYLE_BUILD_FUZZERS)
    add_executable(${t} ${t}.cpp)
    target_link_libraries(${t} PRIVATE ${libs} turnstyle_fuzz_coverage)
    target_compile_options(${t} PRIVATE -fsanitize=fuzzer)
    target_link_options(${t} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
