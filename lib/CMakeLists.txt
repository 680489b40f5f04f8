# turnstyle::core — Eigen and Spectra only (Spectra privately, in .cpp files).
find_package(Spectra REQUIRED)

add_library(turnstyle STATIC
  src/bytes.cpp
  src/checksum.cpp
  src/curves.cpp
  src/descriptors.cpp
  src/diffusion.cpp
  src/face_classes.cpp
  src/group.cpp
  src/laplacian.cpp
  src/library.cpp
  src/library_model.cpp
  src/local_shape.cpp
  src/mesh.cpp
  src/neighborhood.cpp
  src/feature_blob.cpp
  src/model.cpp
  src/normalize.cpp
  src/ordering.cpp
  src/outline.cpp
  src/processor.cpp
  src/parallel.cpp
  src/random.cpp
  src/reeb.cpp
  src/skeleton.cpp
  src/evolution.cpp
  src/repair.cpp
  src/sampling.cpp
  src/slippage.cpp
  src/sort.cpp
  src/sparse_ldlt.cpp
  src/spectral.cpp
  src/status.cpp
  src/style.cpp
  src/synthetic.cpp
  src/topology.cpp
  src/validate.cpp
  src/version.cpp
)
add_library(turnstyle::core ALIAS turnstyle)
set_target_properties(turnstyle PROPERTIES EXPORT_NAME core)
target_include_directories(turnstyle PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(turnstyle
  PUBLIC Eigen3::Eigen Threads::Threads
  PRIVATE $<BUILD_INTERFACE:turnstyle_flags>)
if(TURNSTYLE_HOST_HEADERS)
  target_include_directories(turnstyle SYSTEM PRIVATE $<BUILD_INTERFACE:${TURNSTYLE_HOST_HEADERS}>)
else()
  target_link_libraries(turnstyle PRIVATE $<BUILD_INTERFACE:Spectra::Spectra>)
endif()
target_compile_definitions(turnstyle PRIVATE TURNSTYLE_VERSION_STRING="${PROJECT_VERSION}")
if(TURNSTYLE_BUILD_FUZZERS)
  # The core units the parsers and the bridge call (CMakeLists.txt: turnstyle_fuzz_coverage; the
  # fuzz targets link no other core code they execute — `nm` on them lists the rest as unreached).
  set_source_files_properties(src/bytes.cpp src/checksum.cpp src/mesh.cpp src/status.cpp src/validate.cpp
    PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
endif()
# Sanitizer link flags must reach consumers of the static library inside this build.
if(TURNSTYLE_SANITIZE)
  target_link_options(turnstyle INTERFACE $<BUILD_INTERFACE:-fsanitize=${TURNSTYLE_SANITIZE}>)
endif()

install(TARGETS turnstyle EXPORT turnstyleTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/turnstyle DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
