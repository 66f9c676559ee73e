# A project that uses the installed shadelab package (tests/consumer/run.cmake builds and runs it).
cmake_minimum_required(VERSION 3.20)
project(shadelab_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(shadelab 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE shadelab::shadelab)
