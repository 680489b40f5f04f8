# A separate host project: finds an installed turnstyle with find_package and links it.
cmake_minimum_required(VERSION 3.25)
project(turnstyle_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(turnstyle 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE turnstyle::core turnstyle::io)
