# A tiny project that uses the installed agrivo package, as a user's project would.
cmake_minimum_required(VERSION 3.25)
project(agrivo_consumer LANGUAGES CXX)
find_package(agrivo 0.1 REQUIRED)
add_executable(agrivo_consumer main.cpp)
target_link_libraries(agrivo_consumer PRIVATE agrivo::io agrivo::eval agrivo::camera)
