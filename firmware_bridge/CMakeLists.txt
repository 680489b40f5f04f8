# turnstyle::bridge — wire protocol, transports and session loop (libusb).
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)

add_library(turnstyle_bridge STATIC src/c_api.cpp src/freed_memory.cpp src/group_decision.cpp src/journal.cpp src/loopback.cpp src/protocol.cpp src/scan_result.cpp src/session.cpp src/session_file.cpp src/session_loop.cpp src/usb.cpp src/wire_recording.cpp)
add_library(turnstyle::bridge ALIAS turnstyle_bridge)
set_target_properties(turnstyle_bridge PROPERTIES EXPORT_NAME bridge)
target_include_directories(turnstyle_bridge PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(turnstyle_bridge
  PUBLIC turnstyle_io
  PRIVATE turnstyle_store PkgConfig::LIBUSB $<BUILD_INTERFACE:turnstyle_flags> $<BUILD_INTERFACE:turnstyle_fuzz_coverage>)

install(TARGETS turnstyle_bridge EXPORT turnstyleTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/turnstyle DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES include/turnstyle.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
