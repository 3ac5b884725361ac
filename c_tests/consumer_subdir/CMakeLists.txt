# A consumer that vendors meshseal with add_subdirectory(): the repository's
# CMakeLists.txt builds the Rust library through cargo and exposes meshseal::meshseal.
#   cmake -S c_tests/consumer_subdir -B build/subdir [-DMESHSEAL_CARGO_TARGET_DIR=...]
#   cmake --build build/subdir && build/subdir/consumer && build/subdir/consumer_static
cmake_minimum_required(VERSION 3.16)
project(meshseal_consumer_subdir LANGUAGES C)

get_filename_component(_repo "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
add_subdirectory("${_repo}" meshseal)
if(NOT TARGET meshseal::meshseal OR NOT TARGET meshseal::meshseal_static)
  message(FATAL_ERROR "add_subdirectory(meshseal) did not define meshseal::meshseal and meshseal::meshseal_static")
endif()

add_executable(consumer ../consumer/main.c)
target_link_libraries(consumer PRIVATE meshseal::meshseal m)
add_executable(consumer_static ../consumer/main.c)
target_link_libraries(consumer_static PRIVATE meshseal::meshseal_static m)
