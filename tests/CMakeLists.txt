find_package(doctest REQUIRED)
include(doctest)
include(${PROJECT_SOURCE_DIR}/cmake/TurnstyleTesting.cmake)

# Data paths reach the tests as compile definitions, never through the working directory.
set(TURNSTYLE_TEST_DEFS
  TURNSTYLE_FIXTURES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
  TURNSTYLE_MALFORMED_DIR="${CMAKE_CURRENT_SOURCE_DIR}/malformed")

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

# doctest's main (its whole implementation, ~7 s of compile) is built once and linked into
# every suite, instead of once per suite.
add_library(turnstyle_doctest_main OBJECT support/doctest_main.cpp)
target_link_libraries(turnstyle_doctest_main PRIVATE turnstyle_flags)
if(TURNSTYLE_HOST_HEADERS)
  target_include_directories(turnstyle_doctest_main SYSTEM PUBLIC ${TURNSTYLE_HOST_HEADERS})
else()
  target_link_libraries(turnstyle_doctest_main PUBLIC doctest::doctest)
endif()

function(turnstyle_test name)
  turnstyle_check_test_names(${ARGN})
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE turnstyle_synth turnstyle turnstyle_flags turnstyle_doctest_main)
  if(name MATCHES "^test_(roundtrip|third_party|malformed|gltf_security|manifest)$")
    target_link_libraries(${name} PRIVATE turnstyle_io)
  endif()
  if(name STREQUAL "test_library_store")
    target_link_libraries(${name} PRIVATE turnstyle_store)
  endif()
  if(name MATCHES "^test_(protocol|session|session_file|crash_recovery|groups)$")
    target_link_libraries(${name} PRIVATE turnstyle_bridge)
  endif()
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE ${TURNSTYLE_TEST_DEFS})
  doctest_discover_tests(${name} TEST_PREFIX "${name}:" PROPERTIES ENVIRONMENT "ASAN_OPTIONS=allocator_may_return_null=1")
endfunction()

turnstyle_test(test_checksum lib/test_checksum.cpp)
turnstyle_test(test_bytes lib/test_bytes.cpp)
turnstyle_test(test_mesh lib/test_mesh.cpp)
turnstyle_test(test_validate lib/test_validate.cpp)
turnstyle_test(test_repair lib/test_repair.cpp)
turnstyle_test(test_normalize lib/test_normalize.cpp)
turnstyle_test(test_synthetic lib/test_synthetic.cpp)
turnstyle_test(test_curves lib/test_curves.cpp)
turnstyle_test(test_outline lib/test_outline.cpp)
turnstyle_test(test_scan_conditions lib/test_scan_conditions.cpp)
turnstyle_test(test_verdict lib/test_verdict.cpp)
turnstyle_test(test_slippage lib/test_slippage.cpp)
turnstyle_test(test_descriptors lib/test_descriptors.cpp)
turnstyle_test(test_laplacian lib/test_laplacian.cpp)
turnstyle_test(test_ordering lib/test_ordering.cpp)
turnstyle_test(test_sparse_ldlt lib/test_sparse_ldlt.cpp)
turnstyle_test(test_spectral lib/test_spectral.cpp)
turnstyle_test(test_diffusion lib/test_diffusion.cpp)
turnstyle_test(test_style lib/test_style.cpp)
turnstyle_test(test_label_metric lib/test_label_metric.cpp)
turnstyle_test(test_library lib/test_library.cpp)
turnstyle_test(test_signature lib/test_signature.cpp lib/test_library_neighbourhood.cpp)
turnstyle_test(test_parallel lib/test_parallel.cpp)
turnstyle_test(test_group lib/test_group.cpp)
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
  turnstyle_test(test_library_store io/test_library_store.cpp io/test_compact_features.cpp)
  if(TARGET turnstyle_bridge)
    turnstyle_test(test_protocol bridge/test_protocol.cpp)
    turnstyle_test(test_session bridge/test_session.cpp)
    turnstyle_test(test_groups bridge/test_groups.cpp)
    turnstyle_test(test_session_file bridge/test_session_file.cpp)
    turnstyle_test(test_crash_recovery bridge/test_crash_recovery.cpp)
    # The libusb transport against a umockdev-emulated scanner, run under umockdev-wrapper
    # (its LD_PRELOAD cannot come before the sanitizer runtime, hence verify_asan_link_order).
    find_package(PkgConfig REQUIRED)
    pkg_check_modules(UMOCKDEV REQUIRED IMPORTED_TARGET umockdev-1.0)
    find_program(UMOCKDEV_WRAPPER umockdev-wrapper REQUIRED)
    turnstyle_check_test_names(bridge/test_usb.cpp)
    add_executable(test_usb bridge/test_usb.cpp bridge/usb_scanner_emulator.cpp)
    target_link_libraries(test_usb PRIVATE turnstyle_bridge turnstyle_synth PkgConfig::UMOCKDEV turnstyle_doctest_main turnstyle_flags)
    target_include_directories(test_usb PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    set_target_properties(test_usb PROPERTIES CROSSCOMPILING_EMULATOR
      "env;ASAN_OPTIONS=verify_asan_link_order=0:detect_leaks=0;${UMOCKDEV_WRAPPER}")
    doctest_discover_tests(test_usb TEST_PREFIX "test_usb:")
    # Discovery that found no case would leave nothing to fail: the suite's own count is a test.
    turnstyle_output_test(test_usb_case_count "test cases passing the current filters: [4-9]" COMMAND test_usb --count)
  endif()
  add_subdirectory(fuzz)
endif()

# House rule: no core public header includes an adapter, bridge or solver dependency.
# turnstyle_output_test checks the exit code as well as the text: the same matching text passes
# with the expected code and fails with another one.
turnstyle_output_test(output_test_checks_the_exit_code "^matched\n" EXIT 3 COMMAND sh -c "echo matched && exit 3")
turnstyle_output_test(output_test_refuses_another_exit_code "^matched\n" COMMAND sh -c "echo matched && exit 3")
set_tests_properties(output_test_refuses_another_exit_code PROPERTIES WILL_FAIL TRUE)

# House rule: every include in the core points down a layer (lib/CMakeLists.txt), and the check
# can fail: a tree with an upward include is refused, with the offending line named.
string(REPLACE ";" " " layers "${TURNSTYLE_CORE_LAYERS}")
add_test(NAME core_layers_point_down
  COMMAND ${CMAKE_COMMAND} -DLIB_DIR=${PROJECT_SOURCE_DIR}/lib "-DLAYERS=${layers}"
  -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake)
turnstyle_output_test(core_layers_check_refuses_an_upward_include
  "base/upward.h: layer base includes \"turnstyle/mesh/mesh.h\" of layer mesh, which is not below it.*src/mesh/sideways.cpp: includes \"turnstyle/io/gltf.h\", which is not a core layer"
  EXIT 1
  COMMAND ${CMAKE_COMMAND} -DLIB_DIR=${CMAKE_CURRENT_SOURCE_DIR}/fixtures/layers_upward "-DLAYERS=${layers}"
  -P ${PROJECT_SOURCE_DIR}/cmake/check_layers.cmake)

add_test(NAME public_headers_are_dependency_free
  COMMAND ${CMAKE_COMMAND} -DHEADER_DIR=${PROJECT_SOURCE_DIR}/lib/include -P ${PROJECT_SOURCE_DIR}/cmake/check_public_headers.cmake)

# The CLI: exit codes and one-line errors.
if(TARGET turnstyle_cli)
  # A CLI case that must fail: the exit code and the one line on stderr, both checked
  # (cli_expect_error(NAME EXIT REGEX ARGS...)).
  function(cli_expect_error name code regex)
    add_test(NAME ${name} COMMAND sh -c "\"$0\" \"$@\" 2>&1 >/dev/null; echo exit=$?" $<TARGET_FILE:turnstyle_cli> ${ARGN})
    set_tests_properties(${name} PROPERTIES PASS_REGULAR_EXPRESSION "^turnstyle: ${regex}\nexit=${code}\n$")
  endfunction()
  # The whole help lists every command; a command's --help is its own usage alone, exit 0.
  turnstyle_output_test(cli_help
    "usage: turnstyle COMMAND.*  info MESH.*  analyze MESH.*  outline MESH.*  train MANIFEST.*  classify --model.*  sort --model.*  replace --model.*  synth shapes.*  experiment chess.*  replay JOURNAL.*  serve --usb.*  record --usb.*  demo \\[--report.*exit code 0 on success"
    COMMAND turnstyle_cli --help)
  turnstyle_output_test(cli_command_help "  analyze MESH \\[--outline\\].*  analyze MESH --salient" COMMAND turnstyle_cli analyze --help)
  set_tests_properties(cli_command_help PROPERTIES
    FAIL_REGULAR_EXPRESSION "train MANIFEST|unknown option")
  cli_expect_error(cli_unknown_command_help 2 "unknown command 'frobnicate' \\(see turnstyle --help\\)" frobnicate --help)
  # outline --samples is honoured (the SVG path has 2 × N points) and range-checked.
  turnstyle_output_test(cli_outline_samples "wrote 1 outline\\(s\\) to [^\n]*\n13\n$"
    COMMAND sh -c "\"$0\" outline synth:pawn --samples 7 --svg \"$1\" && grep -o ' L' \"$1\" | wc -l"
    $<TARGET_FILE:turnstyle_cli> ${CMAKE_CURRENT_BINARY_DIR}/outline_samples.svg)
  # outline --manifest: a grid of the manifest's styles (rows) by functions (columns), headed.
  turnstyle_output_test(cli_outline_manifest_grid "wrote 25 outline\\(s\\) to [^\n]*\nrows 5\ncolumns 5\n$"
    COMMAND sh -c "\"$0\" outline --manifest \"$1\" --samples 32 --svg \"$2\" && printf 'rows %s\\ncolumns %s\\n' \"$(grep -c '<text font-weight' \"$2\")\" \"$(grep -c 'text-anchor=.middle. font-weight' \"$2\")\""
    $<TARGET_FILE:turnstyle_cli> ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/real/chess/manifest.csv ${CMAKE_CURRENT_BINARY_DIR}/outline_grid.svg)
  cli_expect_error(cli_outline_meshes_and_manifest 2 "outline needs MESH... or --manifest MANIFEST \\(see turnstyle --help\\)"
    outline synth:pawn --manifest ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/real/chess/manifest.csv --svg ${CMAKE_CURRENT_BINARY_DIR}/unused.svg)
  cli_expect_error(cli_outline_samples_refused 2 "--samples needs a count 2..65536 \\(see turnstyle --help\\)"
    outline synth:pawn --samples 1 --svg ${CMAKE_CURRENT_BINARY_DIR}/unused.svg)
  turnstyle_output_test(cli_info_builtin "\"genus\": 2" COMMAND turnstyle_cli info synth:genus2 --json)
  cli_expect_error(cli_info_missing_file 1 "not_found: '/nonexistent/file.glb' is not a readable file" info /nonexistent/file.glb)
  cli_expect_error(cli_library_no_subcommand 2 "library needs add, merge, learn, info, remove or export \\(see turnstyle --help\\)" library)
  cli_expect_error(cli_library_unknown_subcommand 2 "library: unknown subcommand 'grow' \\(add, merge, learn, info, remove, export\\) \\(see turnstyle --help\\)" library grow x.db)
  cli_expect_error(cli_library_add_bad_shard 2 "--shard needs I/N with 0 <= I < N <= 100000, not '3/3' \\(see turnstyle --help\\)"
                   library add x.db m.csv --shard 3/3)
  cli_expect_error(cli_library_add_shard_not_numbers 2 "--shard needs I/N with 0 <= I < N <= 100000, not '-1/2' \\(see turnstyle --help\\)"
                   library add x.db m.csv --shard -1/2)
  cli_expect_error(cli_library_merge_no_shard 2 "library merge needs DB and at least one SHARD_DB \\(see turnstyle --help\\)" library merge x.db)
  cli_expect_error(cli_library_merge_missing_shard 1 "not_found: library: no such file: /nonexistent/shard.db"
                   library merge ${CMAKE_CURRENT_BINARY_DIR}/merged.db /nonexistent/shard.db)
  cli_expect_error(cli_sort_no_model_nor_library 2 "sort needs --model MODEL or --library DB, and one MANIFEST \\(see turnstyle --help\\)" sort m.csv)
  cli_expect_error(cli_serve_model_and_library 2 "invalid_argument: --model and --library exclude each other"
                   serve --model m.model --library x.db --simulate a.glb)
  cli_expect_error(cli_library_add_no_input 2 "library add needs DB and at least one MANIFEST or JOURNAL \\(see turnstyle --help\\)" library add x.db)
  cli_expect_error(cli_library_add_bad_input 1 "io_error: /nonexistent/x.journal \\(neither a manifest .csv nor a journal\\): journal '/nonexistent/x.journal': No such file or directory"
                   library add ${CMAKE_CURRENT_BINARY_DIR}/unused.db /nonexistent/x.journal)
  cli_expect_error(cli_library_info_missing 1 "not_found: library: no such file: /nonexistent/lib.db" library info /nonexistent/lib.db)
  cli_expect_error(cli_library_learn_missing 1 "not_found: library: no such file: /nonexistent/lib.db" library learn /nonexistent/lib.db)
  cli_expect_error(cli_library_learn_max_pairs 2 "--max-pairs needs a count 10..1099511627776 \\(see turnstyle --help\\)"
                   library learn x.db --max-pairs 3)
  cli_expect_error(cli_classify_model_and_library 2 "classify needs --model MODEL or --library DB, and at least one MESH \\(see turnstyle --help\\)"
                   classify --model m.model --library x.db a.glb)
  cli_expect_error(cli_classify_function_without_library 2 "classify --function is a prefilter of --library \\(see turnstyle --help\\)"
                   classify --model m.model --function molar a.glb)
  cli_expect_error(cli_replace_no_model_nor_library 2 "replace needs --model MODEL or --library DB, --patient MANIFEST and --missing FUNCTION \\(see turnstyle --help\\)"
                   replace --patient p.csv --missing king)
  cli_expect_error(cli_train_library_and_manifest 2 "train needs MANIFEST \\(or --library DB\\) and -o MODEL \\(see turnstyle --help\\)"
                   train m.csv --library x.db -o m.model)
  cli_expect_error(cli_experiment_teeth_refuses_chess_flags 2 "experiment teeth takes no --descriptors \\(its metrics are the 3D descriptors\\) \\(see turnstyle --help\\)"
                   experiment teeth --data /nonexistent --descriptors bogus)
  cli_expect_error(cli_experiment_teeth_refuses_weights 2 "experiment teeth takes no --weights \\(its metrics are the 3D descriptors\\) \\(see turnstyle --help\\)"
                   experiment teeth --data /nonexistent --weights all)
  cli_expect_error(cli_experiment_folds_without_weights 2 "--folds learns the weights on the other folds' sets, so it takes no --weights \\(see turnstyle --help\\)"
                   experiment chess --data /nonexistent --folds 3 --weights all)
  cli_expect_error(cli_experiment_report_without_folds 2 "--report draws the protocol's runs on the whole data, so it takes no --folds \\(see turnstyle --help\\)"
                   experiment chess --data /nonexistent --folds 3 --report /nonexistent/report)
  cli_expect_error(cli_experiment_folds_without_prior 2 "--folds learns its metrics on the other folds' sets, so it takes no --prior \\(see turnstyle --help\\)"
                   experiment chess --data /nonexistent --folds 3 --prior /nonexistent/model.tsm)
  cli_expect_error(cli_experiment_prior_not_all_labels 2 "--prior carries a metric learned elsewhere into each run; --weights all learns from every label \\(see turnstyle --help\\)"
                   experiment chess --data /nonexistent --weights all --prior /nonexistent/model.tsm)
  cli_expect_error(cli_train_missing_prior 1 "not_found: '/nonexistent/model.tsm' is not a readable file"
                   train /nonexistent/manifest.csv -o /nonexistent/out.tsm --prior /nonexistent/model.tsm)
  cli_expect_error(cli_experiment_missing_prior 1 "not_found: '/nonexistent/model.tsm' is not a readable file"
                   experiment chess --data /nonexistent --prior /nonexistent/model.tsm)
  cli_expect_error(cli_experiment_one_fold 2 "--folds needs a count 2..64 \\(see turnstyle --help\\)"
                   experiment chess --data /nonexistent --folds 1)
  cli_expect_error(cli_experiment_bad_weights 2 "--weights is all or training, not 'bogus' \\(see turnstyle --help\\)"
                   experiment chess --data /nonexistent --weights bogus)
  turnstyle_output_test(cli_analyze_reeb "\"loops\": 2" COMMAND turnstyle_cli analyze synth:genus2 --reeb --t 0.5 --json)
  # Single-precision eigenvectors: the same Reeb graph, and the JSON says which precision.
  turnstyle_output_test(cli_analyze_reeb_float32 "\"loops\": 2" COMMAND turnstyle_cli analyze synth:genus2 --reeb --t 0.5 --float32 --json)
  turnstyle_output_test(cli_analyze_eigen_float32 "\"vectors\": \"float32\"" COMMAND turnstyle_cli analyze synth:tentacles --eigen 70 --float32 --json)
  turnstyle_output_test(cli_analyze_salient "\"samples\": 73" COMMAND turnstyle_cli analyze synth:tentacles --salient --json)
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
    COMMAND sh -c "rm -rf \"$1\" && \"$0\" synth shapes -o \"$1\" && cd \"$1\" && \"$0\" record --simulate icosphere.glb torus.glb bent_tube.glb -o session.journal"
            $<TARGET_FILE:turnstyle_cli> ${c_api_dir})
  set_tests_properties(c_api_recording PROPERTIES FIXTURES_SETUP c_api_recording)
  turnstyle_output_test(c_api_replay "missing scanner: [a-z_]+: USB.*foreign journal: parse_error: journal .*foreign.stl' refused, left as it is.*decisions without a model: group decisions need a model.*[1-9][0-9]* results by callback \\([0-9]+ errors\\), [1-9][0-9]* by polling"
    COMMAND c_api_replay ${c_api_dir}/session.journal)
  set_tests_properties(c_api_replay PROPERTIES FIXTURES_REQUIRED c_api_recording WORKING_DIRECTORY ${c_api_dir})
  # --link-fd takes only a connected SOCK_SEQPACKET socket (descriptor 9 is not open here).
  cli_expect_error(cli_serve_link_fd_refused 2 "invalid_argument: file descriptor 9 is not a SOCK_SEQPACKET socket"
                   serve --link-fd 9 --journal ${CMAKE_CURRENT_BINARY_DIR}/unused.journal)
  cli_expect_error(cli_unknown_command 2 "unknown command 'frobnicate' \\(see turnstyle --help\\)" frobnicate)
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
    # The report for anyone's data (issue 37): the chess experiment on the five real sets of
    # tests/fixtures/real/chess, its outline grid, heatmap, confusion and verdicts checked and
    # opened in headless Chromium.
    add_test(NAME cli_experiment_report
      COMMAND turnstyle_cli experiment chess --data ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/real/chess --descriptors outline --quiet
              --report ${CMAKE_CURRENT_BINARY_DIR}/experiment-report)
    set_tests_properties(cli_experiment_report PROPERTIES FIXTURES_SETUP experiment_report TIMEOUT 600)
    add_test(NAME experiment_report_in_chromium
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_experiment_report.py ${CMAKE_CURRENT_BINARY_DIR}/experiment-report
              ${CMAKE_CURRENT_BINARY_DIR}/experiment-report/screenshot.png)
    set_tests_properties(experiment_report_in_chromium PROPERTIES FIXTURES_REQUIRED experiment_report)
    # The same for the teeth experiment, on synthetic teeth (12 styles × 10 tooth types).
    add_test(NAME cli_experiment_teeth_report
      COMMAND ${CMAKE_COMMAND} -DCLI=$<TARGET_FILE:turnstyle_cli> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/experiment-teeth
              -P ${CMAKE_CURRENT_SOURCE_DIR}/tools/experiment_teeth_report.cmake)
    set_tests_properties(cli_experiment_teeth_report PROPERTIES FIXTURES_SETUP experiment_teeth_report TIMEOUT 900)
    add_test(NAME experiment_teeth_report_in_chromium
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/check_experiment_report.py
              ${CMAKE_CURRENT_BINARY_DIR}/experiment-teeth/report ${CMAKE_CURRENT_BINARY_DIR}/experiment-teeth/screenshot.png)
    set_tests_properties(experiment_teeth_report_in_chromium PROPERTIES FIXTURES_REQUIRED experiment_teeth_report)
  endif()
  # Real data (issue 18): chess pieces made by others (DreamChess, BrutalChess, POV-Ray's glass
  # chess and Ville Saari's set), fetched from Debian's archive by tests/realdata/fetch_chess.sh
  # (nothing of them is committed), sorted by the thesis's protocol; fails when the mean
  # mismatches rise above the levels reached (docs/results.md, "Real data"). The knights' data
  # set is three of those sets with their knights (6 functions). The 3D experiment (~30 s in
  # release, weights learned per run from its training labels) runs unsanitized only.
  option(TURNSTYLE_REAL_DATA_TESTS "Fetch real chess pieces from Debian's archive and guard the accuracy on them" ON)
  if(TURNSTYLE_REAL_DATA_TESTS AND Python3_Interpreter_FOUND)
    set(realchess ${CMAKE_CURRENT_BINARY_DIR}/realchess)
    add_test(NAME realdata_chess_fetch COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/realdata/fetch_chess.sh ${realchess} ${Python3_EXECUTABLE})
    set_tests_properties(realdata_chess_fetch PROPERTIES FIXTURES_SETUP realchess TIMEOUT 300)
    add_test(NAME realdata_chess_outline
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/realdata/check_chess.py $<TARGET_FILE:turnstyle_cli> ${realchess}
              outline all "1.65,1.2,1.0/1.2,1.1,0.6")
    add_test(NAME realdata_knights_outline
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/realdata/check_chess.py $<TARGET_FILE:turnstyle_cli> ${realchess}/knights
              outline all "1.4,0.6,1.4/0.5,0.4,0.5")
    set_tests_properties(realdata_chess_outline realdata_knights_outline PROPERTIES FIXTURES_REQUIRED realchess)
    if(NOT TURNSTYLE_SANITIZE)
      # Each real set on the turntable as one named group against a model of the other three:
      # serve --sort places 20 of the 20 functions (outline, height+width; the pieces' own
      # labels: 16; docs/results.md). Unsanitized only (four trainings: ~125 s under ASan; the
      # group decision's memory safety is the CLI suites' serve --sort cases).
      add_test(NAME realdata_chess_groups
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/realdata/check_groups.py $<TARGET_FILE:turnstyle_cli> ${realchess} outline 19)
      # 3D descriptors with each run's training weights (no TCF is defined: every family of
      # metrics weighs the same): 0.60 / 0.60 / 0.00 and 0.30 / 0.30 / 0.00; the bounds leave
      # the ±0.4 that another sampling seed moves them (docs/results.md).
      add_test(NAME realdata_chess_3d
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/realdata/check_chess.py $<TARGET_FILE:turnstyle_cli> ${realchess}
                3d training "1.0,1.0,0.5/0.8,0.8,0.5")
      # The knights with 3D descriptors (0.44 / 0.44 / 0.00 single- and multi-step; ~7 s).
      add_test(NAME realdata_knights_3d
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/realdata/check_chess.py $<TARGET_FILE:turnstyle_cli> ${realchess}/knights
                3d training "0.9,0.9,0.5/0.9,0.9,0.5")
      set_tests_properties(realdata_chess_3d realdata_knights_3d realdata_chess_groups PROPERTIES FIXTURES_REQUIRED realchess TIMEOUT 600)
      # The nine real sets (issue 37): the four above and the five of tests/fixtures/real/chess,
      # on which no method was chosen before they were added. 9-set runs of the protocol with each
      # run's training weights (experiment chess's default), train's default descriptors (all)
      # and the outline; and leave-sets-out (--folds 3: weights learned with every label of the
      # other six sets). Bounds: the levels of 2026-12-24 (docs/results.md) plus 0.4 mismatch per
      # run, or 0.03 of the unknowns, for ties that break differently on other builds.
      set(realnine ${CMAKE_CURRENT_BINARY_DIR}/realnine)
      add_test(NAME realdata_nine_sets COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/realdata/nine_sets.sh ${realnine} ${realchess}
               ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/real/chess)
      set_tests_properties(realdata_nine_sets PROPERTIES FIXTURES_REQUIRED realchess FIXTURES_SETUP realnine)
      add_test(NAME realdata_nine_outline
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/realdata/check_chess.py $<TARGET_FILE:turnstyle_cli> ${realnine}
                outline default "13.2,6.0,9.7/9.2,2.95,7.75")
      add_test(NAME realdata_nine_all
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/realdata/check_chess.py $<TARGET_FILE:turnstyle_cli> ${realnine}
                all training "10.15,7.85,4.4/8.0,5.9,4.2")
      add_test(NAME realdata_nine_folds_all
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/realdata/check_folds.py $<TARGET_FILE:turnstyle_cli> ${realnine}
                all 3 "0.195,0.16,0.08/0.175,0.14,0.08" "0.13,0.10,0.07/0.12,0.10,0.065")
      set_tests_properties(realdata_nine_outline realdata_nine_all realdata_nine_folds_all PROPERTIES FIXTURES_REQUIRED realnine TIMEOUT 600)
      # A lab's labelled library (issue 37, step 3): the function and style metrics learned on
      # the four Debian sets (`train`) carried into every run of the protocol on the five others
      # (`experiment chess --prior`), which no method was chosen on. Bounds: the levels of
      # 2026-12-25 (docs/results.md) plus 0.4 mismatch per run; without the prior the same runs
      # give 6.68 / 5.84 / 1.52 single-step, over the function bound.
      add_test(NAME realdata_prior_train
        COMMAND turnstyle_cli train ${realchess}/manifest.csv -o ${CMAKE_CURRENT_BINARY_DIR}/prior-debian4.tsm --quiet)
      set_tests_properties(realdata_prior_train PROPERTIES FIXTURES_REQUIRED realchess FIXTURES_SETUP realprior)
      add_test(NAME realdata_five_prior_all
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/realdata/check_chess.py $<TARGET_FILE:turnstyle_cli>
                ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/real/chess all default "5.2,4.65,1.2/5.55,5.1,0.96"
                ${CMAKE_CURRENT_BINARY_DIR}/prior-debian4.tsm ${realchess})
      # The same prior through train --prior and sort, run for run equal to the experiment's.
      add_test(NAME realdata_train_prior_sort
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/realdata/check_train_prior.py $<TARGET_FILE:turnstyle_cli>
                ${CMAKE_CURRENT_BINARY_DIR}/prior-debian4.tsm ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/real/chess ${CMAKE_CURRENT_BINARY_DIR}/train-prior
                FreeCAD_nicoguaro pawn SceneVR_chess rook)
      set_tests_properties(realdata_five_prior_all realdata_train_prior_sort PROPERTIES FIXTURES_REQUIRED "realchess;realprior" TIMEOUT 600)
      # One patient's 28 real crowns (sjtu-0, MIT, in tests/fixtures/real/teeth): a model of one
      # side sorts the other side's tooth types and ranks the mirror crown as a replacement
      # (docs/results.md, "Real crowns"). Unsanitized only (~40 s).
      add_test(NAME realdata_crowns
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/realdata/check_crowns.py $<TARGET_FILE:turnstyle_cli>
                ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/real/teeth/sjtu-0 ${CMAKE_CURRENT_BINARY_DIR}/realcrowns 19 19 6 15 22)
      set_tests_properties(realdata_crowns PROPERTIES TIMEOUT 300)
      # Sixteen real bodies (CGAL's data set, fetched from Debian's libcgal-demo) in three other
      # poses each, classified against a model of their rest poses (issue 18's ≥ 95 %):
      # docs/results.md, "Real data: bodies in other poses". Unsanitized only (~60 s).
      set(realposes ${CMAKE_CURRENT_BINARY_DIR}/realposes)
      add_test(NAME realdata_poses_fetch COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/realdata/fetch_poses.sh ${realposes} ${Python3_EXECUTABLE})
      set_tests_properties(realdata_poses_fetch PROPERTIES FIXTURES_SETUP realposes TIMEOUT 300)
      add_test(NAME realdata_poses_outline
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/realdata/check_poses.py $<TARGET_FILE:turnstyle_cli> ${realposes} outline 41)
      add_test(NAME realdata_poses_3d
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/realdata/check_poses.py $<TARGET_FILE:turnstyle_cli> ${realposes} 3d 47)
      # The isometry-invariant metrics: ShapeDNA and the ADF signature with the 3D descriptors
      # (48 of 48) and alone (--descriptors spectral: 47).
      add_test(NAME realdata_poses_3d_spectral
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/realdata/check_poses.py $<TARGET_FILE:turnstyle_cli> ${realposes} 3d+spectral 48)
      add_test(NAME realdata_poses_spectral
        COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/realdata/check_poses.py $<TARGET_FILE:turnstyle_cli> ${realposes} spectral 47)
      set_tests_properties(realdata_poses_outline realdata_poses_3d realdata_poses_3d_spectral realdata_poses_spectral
                           PROPERTIES FIXTURES_REQUIRED realposes TIMEOUT 600)
    endif()
  endif()
endif()


# The style/function commands end to end (synth chess → train → classify/sort/replace).
if(TARGET turnstyle_cli)
  find_package(nlohmann_json 3.9 REQUIRED)
  # The Slurm job-array example of docs/library.md, run with the task ids set by hand.
  turnstyle_output_test(slurm_example "slurm example: 3 shards merged = one add \\(10 shapes\\)"
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tools/slurm_example.sh $<TARGET_FILE:turnstyle_cli>
    ${PROJECT_SOURCE_DIR}/docs/examples/slurm_library.sh ${CMAKE_CURRENT_BINARY_DIR}/slurm_example)
  turnstyle_check_test_names(tools/test_cli_library.cpp)
  add_executable(test_cli_library tools/test_cli_library.cpp)
  target_link_libraries(test_cli_library PRIVATE turnstyle_doctest_main nlohmann_json::nlohmann_json turnstyle_bridge turnstyle_io turnstyle_store turnstyle_flags)
  target_compile_definitions(test_cli_library PRIVATE TURNSTYLE_CLI_PATH="$<TARGET_FILE:turnstyle_cli>")
  target_include_directories(test_cli_library PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(test_cli_library turnstyle_cli)
  doctest_discover_tests(test_cli_library TEST_PREFIX "test_cli_library:")
  turnstyle_check_test_names(tools/test_cli_style.cpp)
  add_executable(test_cli_style tools/test_cli_style.cpp)
  find_package(nlohmann_json 3.9 REQUIRED)
  target_link_libraries(test_cli_style PRIVATE turnstyle_doctest_main nlohmann_json::nlohmann_json turnstyle_bridge turnstyle_flags)
  target_compile_definitions(test_cli_style PRIVATE TURNSTYLE_CLI_PATH="$<TARGET_FILE:turnstyle_cli>")
  target_include_directories(test_cli_style PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(test_cli_style turnstyle_cli)
  doctest_discover_tests(test_cli_style TEST_PREFIX "test_cli_style:")
  # `serve` SIGKILLed at random points with a scanner on a socket (issue 20).
  turnstyle_check_test_names(tools/test_serve_crash.cpp)
  add_executable(test_serve_crash tools/test_serve_crash.cpp)
  target_link_libraries(test_serve_crash PRIVATE turnstyle_doctest_main turnstyle_bridge turnstyle_flags)
  target_compile_definitions(test_serve_crash PRIVATE TURNSTYLE_CLI_PATH="$<TARGET_FILE:turnstyle_cli>")
  add_dependencies(test_serve_crash turnstyle_cli)
  doctest_discover_tests(test_serve_crash TEST_PREFIX "test_serve_crash:")
endif()

# Every program under tools/ answers --help with its usage and exit 0, and a benchmark refuses an
# option where its data folder or count is due (bench_library --help once filled a folder so named).
if(TARGET bench_curves)
  foreach(bench bench_assignment bench_bridge bench_curves bench_descriptors bench_eigs bench_groups
          bench_library bench_reeb bench_scan_latency bench_sort)
    turnstyle_output_test(${bench}_help "^usage: ${bench} " COMMAND ${bench} --help)
  endforeach()
  turnstyle_output_test(bench_library_refuses_an_option_for_its_folder "^usage: bench_library DIR" EXIT 2
    COMMAND bench_library --sizes 10)
endif()
foreach(script build.sh bootstrap.sh bench/eigs.sh bench/assignment.sh bench/get_openblas.sh bench/serve_kills.sh)
  string(REPLACE "/" "_" id ${script})
  turnstyle_output_test(tools_${id}_help "Usage|usage|README commands|Installs every"
    COMMAND ${PROJECT_SOURCE_DIR}/tools/${script} --help)
endforeach()
