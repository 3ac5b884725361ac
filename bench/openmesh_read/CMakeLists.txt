# Baseline for meshseal's benchmark: how long OpenMesh takes to read a binary
# PLY into a TriMesh. Built and run by `cargo run --release --example bench`
# (into $CARGO_TARGET_DIR/openmesh_read), or by hand:
#   cmake -S bench/openmesh_read -B /tmp/om -DCMAKE_BUILD_TYPE=Release
#   cmake --build /tmp/om && /tmp/om/openmesh_read mesh.ply 5
cmake_minimum_required(VERSION 3.13)
project(openmesh_read CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Debian's libopenmesh-dev ships a CMake config with imported targets.
find_package(OpenMesh REQUIRED CONFIG)

add_executable(openmesh_read openmesh_read.cpp)
target_link_libraries(openmesh_read PRIVATE OpenMeshCore)
