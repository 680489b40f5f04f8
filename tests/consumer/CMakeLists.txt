# A separate host project: finds an installed turnstyle with find_package and links it.
cmake_minimum_required(VERSION 3.25)
project(turnstyle_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(turnstyle 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE turnstyle::core turnstyle::synth turnstyle::io turnstyle::store)
# The C API from a C program (turnstyle.h); C++ links it, the libraries being C++.
add_executable(replay_c replay.c)
target_link_libraries(replay_c PRIVATE turnstyle::bridge)
set_target_properties(replay_c PROPERTIES LINKER_LANGUAGE CXX)
