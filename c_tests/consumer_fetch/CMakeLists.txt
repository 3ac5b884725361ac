# A consumer that gets meshseal with FetchContent, here from a local path
# (MESHSEAL_SOURCE, default: this repository); with a release it would be
#   FetchContent_Declare(meshseal URL https://.../meshseal-0.1.0.tar.gz URL_HASH SHA256=...)
#   cmake -S c_tests/consumer_fetch -B build/fetch && cmake --build build/fetch && build/fetch/consumer
cmake_minimum_required(VERSION 3.16)
project(meshseal_consumer_fetch LANGUAGES C)

get_filename_component(_repo "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
set(MESHSEAL_SOURCE "${_repo}" CACHE PATH "meshseal source tree to fetch from")
include(FetchContent)
FetchContent_Declare(meshseal SOURCE_DIR "${MESHSEAL_SOURCE}")
FetchContent_MakeAvailable(meshseal)

add_executable(consumer ../consumer/main.c)
target_link_libraries(consumer PRIVATE meshseal::meshseal m)
