# turnstyle::core — Eigen and Spectra only (Spectra privately, in .cpp files).
#
# The core's layers, lowest first: a module includes only its own layer's headers and those of
# the layers below it (siblings — shape and reeb — not each other). Sources and public headers
# sit in one folder per layer (src/LAYER/, include/turnstyle/LAYER/), and the CTest
# core_layers_point_down (cmake/check_layers.cmake) fails on an include that runs up or sideways.
#   base      Status/Result, Limits, bytes, CRCs, random streams, the worker pool
#   mesh      Mesh, validation, repair, topology, normalization, sampling, neighbourhoods
#   spectral  Laplacians, orderings, the sparse LDLᵀ, eigenpairs, diffusion (ADF, HKS)
#   shape     outline curves and their distances, local descriptors, the feature types and blob
#   reeb      Reeb graphs, skeletons, their evolution over scales
#   decide    style/function likelihoods, assignment, the Model, group decisions
#   store     the LibraryStore interface and models learned from a library
#   pipeline  the Processor and the verdict on each scan's features
set(TURNSTYLE_CORE_LAYERS "base;mesh;spectral;shape,reeb;decide;store;pipeline" CACHE INTERNAL
  "The core's layers, lowest first; comma-separated names are siblings")
find_package(Spectra REQUIRED)

set(turnstyle_base_sources
  src/base/bytes.cpp
  src/base/checksum.cpp
  src/base/parallel.cpp
  src/base/random.cpp
  src/base/status.cpp
  src/base/version.cpp
)
set(turnstyle_mesh_sources
  src/mesh/face_classes.cpp
  src/mesh/mesh.cpp
  src/mesh/neighborhood.cpp
  src/mesh/normalize.cpp
  src/mesh/repair.cpp
  src/mesh/sampling.cpp
  src/mesh/topology.cpp
  src/mesh/validate.cpp
)
set(turnstyle_spectral_sources
  src/spectral/diffusion.cpp
  src/spectral/laplacian.cpp
  src/spectral/ordering.cpp
  src/spectral/sparse_ldlt.cpp
  src/spectral/spectral.cpp
)
set(turnstyle_shape_sources
  src/shape/curves.cpp
  src/shape/descriptors.cpp
  src/shape/feature_blob.cpp
  src/shape/local_shape.cpp
  src/shape/outline.cpp
  src/shape/slippage.cpp
)
set(turnstyle_reeb_sources
  src/reeb/evolution.cpp
  src/reeb/reeb.cpp
  src/reeb/skeleton.cpp
)
set(turnstyle_decide_sources
  src/decide/group.cpp
  src/decide/label_metric.cpp
  src/decide/model.cpp
  src/decide/sort.cpp
  src/decide/style.cpp
)
set(turnstyle_store_sources
  src/store/library.cpp
  src/store/library_index.cpp
  src/store/library_model.cpp
  src/store/library_neighbourhood.cpp
  src/store/signature.cpp
)
set(turnstyle_pipeline_sources
  src/pipeline/processor.cpp
  src/pipeline/verdict.cpp
)

add_library(turnstyle STATIC
  ${turnstyle_base_sources}
  ${turnstyle_mesh_sources}
  ${turnstyle_spectral_sources}
  ${turnstyle_shape_sources}
  ${turnstyle_reeb_sources}
  ${turnstyle_decide_sources}
  ${turnstyle_store_sources}
  ${turnstyle_pipeline_sources}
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
  set_source_files_properties(src/base/bytes.cpp src/base/checksum.cpp src/mesh/mesh.cpp src/base/status.cpp src/mesh/validate.cpp
    PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
endif()
# Sanitizer link flags must reach consumers of the static library inside this build.
if(TURNSTYLE_SANITIZE)
  target_link_options(turnstyle INTERFACE $<BUILD_INTERFACE:-fsanitize=${TURNSTYLE_SANITIZE}>)
endif()

install(TARGETS turnstyle EXPORT turnstyleTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/turnstyle DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# Test-data generators (synthetic meshes and features): their own target, not the core.
add_subdirectory(synth)
