find_package(doctest REQUIRED)
include(doctest)

# Data paths reach the tests as compile definitions, never through the working directory.
set(TURNSTYLE_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Third-party test data (shared/data)")
set(TURNSTYLE_TEST_DEFS
  TURNSTYLE_FIXTURES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
  TURNSTYLE_MALFORMED_DIR="${CMAKE_CURRENT_SOURCE_DIR}/malformed"
  TURNSTYLE_SHARED_DATA_DIR="${TURNSTYLE_SHARED_DATA}")

# turnstyle_test(NAME SOURCES...) links the core; tests of the adapters add turnstyle_io.
# doctest_discover_tests splits test names at ';' (a CMake list), so such a case would never
# run under CTest: refuse it at configure time.
function(turnstyle_check_test_names)
  foreach(source ${ARGN})
    file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/${source} bad REGEX "TEST_CASE\\(\"[^\"]*;")
    if(bad)
      message(FATAL_ERROR "${source}: a TEST_CASE name contains ';', which CTest would split: ${bad}")
    endif()
  endforeach()
endfunction()

function(turnstyle_test name)
  turnstyle_check_test_names(${ARGN})
  add_executable(${name} ${ARGN} support/doctest_main.cpp)
  target_link_libraries(${name} PRIVATE turnstyle turnstyle_flags)
  if(TURNSTYLE_HOST_HEADERS)
    target_include_directories(${name} SYSTEM PRIVATE ${TURNSTYLE_HOST_HEADERS})
  else()
    target_link_libraries(${name} PRIVATE doctest::doctest)
  endif()
  if(name MATCHES "^test_(roundtrip|third_party|malformed|gltf_security|manifest)$")
    target_link_libraries(${name} PRIVATE turnstyle_io)
  endif()
  if(name MATCHES "^test_(protocol|session|crash_recovery)$")
    target_link_libraries(${name} PRIVATE turnstyle_bridge)
  endif()
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE ${TURNSTYLE_TEST_DEFS})
  doctest_discover_tests(${name} TEST_PREFIX "${name}:" PROPERTIES ENVIRONMENT "ASAN_OPTIONS=allocator_may_return_null=1")
endfunction()

turnstyle_test(test_checksum lib/test_checksum.cpp)
turnstyle_test(test_mesh lib/test_mesh.cpp)
turnstyle_test(test_validate lib/test_validate.cpp)
turnstyle_test(test_repair lib/test_repair.cpp)
turnstyle_test(test_normalize lib/test_normalize.cpp)
turnstyle_test(test_synthetic lib/test_synthetic.cpp)
turnstyle_test(test_curves lib/test_curves.cpp)
turnstyle_test(test_outline lib/test_outline.cpp)
turnstyle_test(test_slippage lib/test_slippage.cpp)
turnstyle_test(test_descriptors lib/test_descriptors.cpp)
turnstyle_test(test_laplacian lib/test_laplacian.cpp)
turnstyle_test(test_ordering lib/test_ordering.cpp)
turnstyle_test(test_sparse_ldlt lib/test_sparse_ldlt.cpp)
turnstyle_test(test_spectral lib/test_spectral.cpp)
turnstyle_test(test_diffusion lib/test_diffusion.cpp)
turnstyle_test(test_style lib/test_style.cpp)
turnstyle_test(test_model lib/test_model.cpp)
turnstyle_test(test_reeb lib/test_reeb.cpp)
turnstyle_test(test_skeleton lib/test_skeleton.cpp)
turnstyle_test(test_evolution lib/test_evolution.cpp)
if(TARGET turnstyle_io)
  turnstyle_test(test_roundtrip io/test_roundtrip.cpp)
  turnstyle_test(test_third_party io/test_third_party.cpp)
  turnstyle_test(test_malformed io/test_malformed.cpp)
  turnstyle_test(test_gltf_security io/test_gltf_security.cpp)
  turnstyle_test(test_manifest io/test_manifest.cpp)
  if(TARGET turnstyle_bridge)
    turnstyle_test(test_protocol bridge/test_protocol.cpp)
    turnstyle_test(test_session bridge/test_session.cpp)
    turnstyle_test(test_crash_recovery bridge/test_crash_recovery.cpp)
    # The libusb transport against a umockdev-emulated scanner, run under umockdev-wrapper
    # (its LD_PRELOAD cannot come before the sanitizer runtime, hence verify_asan_link_order).
    find_package(PkgConfig REQUIRED)
    pkg_check_modules(UMOCKDEV REQUIRED IMPORTED_TARGET umockdev-1.0)
    find_program(UMOCKDEV_WRAPPER umockdev-wrapper REQUIRED)
    turnstyle_check_test_names(bridge/test_usb.cpp)
    add_executable(test_usb bridge/test_usb.cpp bridge/usb_scanner_emulator.cpp support/doctest_main.cpp)
    target_link_libraries(test_usb PRIVATE turnstyle_bridge PkgConfig::UMOCKDEV doctest::doctest turnstyle_flags)
    set_target_properties(test_usb PROPERTIES CROSSCOMPILING_EMULATOR
      "env;ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=0;${UMOCKDEV_WRAPPER}")
    doctest_discover_tests(test_usb TEST_PREFIX "test_usb:")
  endif()
  add_subdirectory(fuzz)
endif()

# House rule: no core public header includes an adapter, bridge or solver dependency.
add_test(NAME public_headers_are_dependency_free
  COMMAND ${CMAKE_COMMAND} -DHEADER_DIR=${PROJECT_SOURCE_DIR}/lib/include -P ${PROJECT_SOURCE_DIR}/cmake/check_public_headers.cmake)

# The CLI: exit codes and one-line errors.
if(TARGET turnstyle_cli)
  add_test(NAME cli_help COMMAND turnstyle_cli --help)
  add_test(NAME cli_info_builtin COMMAND turnstyle_cli info synth:genus2 --json)
  set_tests_properties(cli_info_builtin PROPERTIES PASS_REGULAR_EXPRESSION "\"genus\": 2")
  add_test(NAME cli_info_missing_file COMMAND turnstyle_cli info /nonexistent/file.glb)
  set_tests_properties(cli_info_missing_file PROPERTIES WILL_FAIL TRUE)
  add_test(NAME cli_analyze_reeb COMMAND turnstyle_cli analyze synth:genus2 --reeb --t 0.5 --json)
  set_tests_properties(cli_analyze_reeb PROPERTIES PASS_REGULAR_EXPRESSION "\"loops\": 2")
  # Single-precision eigenvectors: the same Reeb graph, and the JSON says which precision.
  add_test(NAME cli_analyze_reeb_float32 COMMAND turnstyle_cli analyze synth:genus2 --reeb --t 0.5 --float32 --json)
  set_tests_properties(cli_analyze_reeb_float32 PROPERTIES PASS_REGULAR_EXPRESSION "\"loops\": 2")
  add_test(NAME cli_analyze_eigen_float32 COMMAND turnstyle_cli analyze synth:tentacles --eigen 70 --float32 --json)
  set_tests_properties(cli_analyze_eigen_float32 PROPERTIES PASS_REGULAR_EXPRESSION "\"vectors\": \"float32\"")
  add_test(NAME cli_analyze_salient COMMAND turnstyle_cli analyze synth:tentacles --salient --json)
  set_tests_properties(cli_analyze_salient PROPERTIES PASS_REGULAR_EXPRESSION "\"samples\": 73")
  # serve / record without the scanner: a one-line message and exit code 1, promptly.
  foreach(cmd "serve" "record -o ${CMAKE_CURRENT_BINARY_DIR}/unused.journal")
    string(REGEX MATCH "^[a-z]+" name "${cmd}")
    add_test(NAME cli_${name}_without_device
      COMMAND sh -c "\"$0\" ${cmd} --usb 1209:0005; echo exit=$?" $<TARGET_FILE:turnstyle_cli>)
    set_tests_properties(cli_${name}_without_device PROPERTIES TIMEOUT 20
      PASS_REGULAR_EXPRESSION "(no device 1209:0005 is connected|libusb cannot start)[^\n]*\nexit=1")
  endforeach()
  # The C API from C (tests/consumer/replay.c; CI also builds it against the installed
  # package) over a recording the simulator streamed through `record --simulate`.
  add_executable(c_api_replay consumer/replay.c)
  target_link_libraries(c_api_replay PRIVATE turnstyle_bridge)
  set_target_properties(c_api_replay PROPERTIES LINKER_LANGUAGE CXX)
  set(c_api_dir ${CMAKE_CURRENT_BINARY_DIR}/c_api)
  add_test(NAME c_api_recording
    COMMAND sh -c "rm -rf \"$1\" && \"$0\" synth shapes -o \"$1\" && \"$0\" record --simulate \"$1\"/*.glb -o \"$1\"/session.journal"
            $<TARGET_FILE:turnstyle_cli> ${c_api_dir})
  set_tests_properties(c_api_recording PROPERTIES FIXTURES_SETUP c_api_recording)
  add_test(NAME c_api_replay COMMAND c_api_replay ${c_api_dir}/session.journal WORKING_DIRECTORY ${c_api_dir})
  set_tests_properties(c_api_replay PROPERTIES FIXTURES_REQUIRED c_api_recording
    PASS_REGULAR_EXPRESSION "missing scanner: [a-z_]+: USB.*[1-9][0-9]* results by callback \\([0-9]+ errors\\), [1-9][0-9]* by polling")
  add_test(NAME cli_unknown_command COMMAND turnstyle_cli frobnicate)
  set_tests_properties(cli_unknown_command PROPERTIES WILL_FAIL TRUE)
  # The main job (quick variant: 5 chess sets, 300 descriptor base points), then its report
  # opened in headless Chromium.
  add_test(NAME cli_demo COMMAND turnstyle_cli demo --quick --quiet --report ${CMAKE_CURRENT_BINARY_DIR}/demo-report)
  set_tests_properties(cli_demo PROPERTIES FIXTURES_SETUP demo_report TIMEOUT 1200)
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME demo_report_in_chromium
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_report.py ${CMAKE_CURRENT_BINARY_DIR}/demo-report
              ${CMAKE_CURRENT_BINARY_DIR}/demo-report/screenshot.png)
    set_tests_properties(demo_report_in_chromium PROPERTIES FIXTURES_REQUIRED demo_report)
  endif()
endif()


# The style/function commands end to end (synth chess → train → classify/sort/replace).
if(TARGET turnstyle_cli)
  turnstyle_check_test_names(tools/test_cli_style.cpp)
  add_executable(test_cli_style tools/test_cli_style.cpp support/doctest_main.cpp)
  find_package(nlohmann_json 3.9 REQUIRED)
  target_link_libraries(test_cli_style PRIVATE doctest::doctest nlohmann_json::nlohmann_json turnstyle_bridge turnstyle_flags)
  target_compile_definitions(test_cli_style PRIVATE TURNSTYLE_CLI_PATH="$<TARGET_FILE:turnstyle_cli>")
  add_dependencies(test_cli_style turnstyle_cli)
  doctest_discover_tests(test_cli_style TEST_PREFIX "test_cli_style:")
endif()
