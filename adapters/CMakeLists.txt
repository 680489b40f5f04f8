# turnstyle::io — mesh files: glTF/GLB (tinygltf, compiled here without images), Draco, PLY,
# OBJ, STL, OFF.
find_package(draco CONFIG REQUIRED)
find_package(nlohmann_json 3.9 REQUIRED)

add_library(turnstyle_io STATIC
  src/draco.cpp
  src/gltf.cpp
  src/manifest.cpp
  src/mesh_features.cpp
  src/model_file.cpp
  src/mesh_io.cpp
  src/obj.cpp
  src/off.cpp
  src/ply.cpp
  src/stl.cpp
  src/tinygltf_impl.cpp
)
add_library(turnstyle::io ALIAS turnstyle_io)
set_target_properties(turnstyle_io PROPERTIES EXPORT_NAME io)
target_include_directories(turnstyle_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(turnstyle_io
  PUBLIC turnstyle
  PRIVATE draco::draco $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> $<BUILD_INTERFACE:turnstyle_flags> $<BUILD_INTERFACE:turnstyle_fuzz_coverage>)
# Geometry only: no image decoding or writing, no external images, no tinygltf Draco path.
target_compile_definitions(turnstyle_io PRIVATE
  TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE TINYGLTF_NO_EXTERNAL_IMAGE)
# tinygltf's implementation is third-party code: our warning flags do not apply to it.
set_source_files_properties(src/tinygltf_impl.cpp PROPERTIES COMPILE_OPTIONS "-w")

# turnstyle::store — the shape library in SQLite (Debian libsqlite3-dev), apart from turnstyle::io
# so that a host that reads meshes does not link a database.
find_package(SQLite3 REQUIRED)
add_library(turnstyle_store STATIC src/compact_features.cpp src/sqlite_library.cpp)
add_library(turnstyle::store ALIAS turnstyle_store)
set_target_properties(turnstyle_store PROPERTIES EXPORT_NAME store)
target_include_directories(turnstyle_store PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(turnstyle_store
  PUBLIC turnstyle SQLite::SQLite3
  PRIVATE $<BUILD_INTERFACE:turnstyle_flags> $<BUILD_INTERFACE:turnstyle_fuzz_coverage>)

# turnstyle_json — the JSON documents of results, one builder for the CLI and the Python module
# (build tree only: nlohmann::json is in its interface).
add_library(turnstyle_json STATIC json/results_json.cpp)
target_include_directories(turnstyle_json PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/json)
target_link_libraries(turnstyle_json PUBLIC turnstyle nlohmann_json::nlohmann_json PRIVATE turnstyle_flags turnstyle_fuzz_coverage)

install(TARGETS turnstyle_io turnstyle_store EXPORT turnstyleTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/turnstyle DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
