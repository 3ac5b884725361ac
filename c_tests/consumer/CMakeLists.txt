# A minimal consumer of an installed meshseal:
#   cmake -S c_tests/consumer -B build/consumer -DCMAKE_PREFIX_PATH=PREFIX
#   cmake --build build/consumer && build/consumer/consumer && build/consumer/consumer_static
cmake_minimum_required(VERSION 3.16)
project(meshseal_consumer LANGUAGES C)

find_package(meshseal 0.1 CONFIG REQUIRED COMPONENTS static)

add_executable(consumer main.c)
target_link_libraries(consumer PRIVATE meshseal::meshseal m)

add_executable(consumer_static main.c)
target_link_libraries(consumer_static PRIVATE meshseal::meshseal_static m)
