# turnstyle::synth — synthetic meshes (analytic shapes, scanned chess pieces, tooth crowns) and
# synthetic features for tests, tools, benchmarks and the demo. Built on the core's public API
# and not part of it: its header lives under its own include root, and no core module may
# include it (core_layers_point_down). Installed beside the core for a host's own tests.
add_library(turnstyle_synth STATIC synthetic.cpp)
add_library(turnstyle::synth ALIAS turnstyle_synth)
set_target_properties(turnstyle_synth PROPERTIES EXPORT_NAME synth)
target_include_directories(turnstyle_synth PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(turnstyle_synth PUBLIC turnstyle PRIVATE $<BUILD_INTERFACE:turnstyle_flags>)

install(TARGETS turnstyle_synth EXPORT turnstyleTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/turnstyle DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
