# The Python module `turnstyle` (issue 22): pybind11 (Debian pybind11-dev) over the core, the
# file formats, the SQLite store and the JSON documents. Built into
# ${CMAKE_CURRENT_BINARY_DIR}/turnstyle (the package: the extension beside the .py files), so
# that PYTHONPATH=<build>/adapters/python imports it; pytest runs its tests (CTest python_tests).
find_package(pybind11 2.6 CONFIG REQUIRED)  # found by the top-level CMakeLists.txt already
set(package_dir ${CMAKE_CURRENT_BINARY_DIR}/turnstyle)
pybind11_add_module(turnstyle_python MODULE NO_EXTRAS src/module.cpp src/geometry.cpp src/shapes.cpp)
set_target_properties(turnstyle_python PROPERTIES OUTPUT_NAME _turnstyle LIBRARY_OUTPUT_DIRECTORY ${package_dir})
target_link_libraries(turnstyle_python PRIVATE turnstyle_json turnstyle_store turnstyle_io turnstyle_synth turnstyle turnstyle_flags)
# The package's Python files beside the extension (configure_file: copied again whenever one
# changes).
foreach(f __init__.py __init__.pyi py.typed batch.py)
  configure_file(turnstyle/${f} ${package_dir}/${f} COPYONLY)
endforeach()

if(TURNSTYLE_BUILD_TESTS AND TARGET turnstyle_cli)
  turnstyle_output_test(python_tests "[0-9]+ passed"
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_tests PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};TURNSTYLE_CLI=$<TARGET_FILE:turnstyle_cli>;PYTHONDONTWRITEBYTECODE=1"
    FAIL_REGULAR_EXPRESSION "[0-9]+ (failed|error)")
endif()

# cmake --install: the package into <prefix>/lib/python3.X/dist-packages/turnstyle, where
# Debian's python3 looks under /usr/local (the default prefix).
set(TURNSTYLE_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages" CACHE PATH
    "Where cmake --install puts the Python package (relative to the prefix)")
install(TARGETS turnstyle_python LIBRARY DESTINATION ${TURNSTYLE_PYTHON_INSTALL_DIR}/turnstyle)
install(FILES turnstyle/__init__.py turnstyle/__init__.pyi turnstyle/py.typed turnstyle/batch.py
        DESTINATION ${TURNSTYLE_PYTHON_INSTALL_DIR}/turnstyle)
