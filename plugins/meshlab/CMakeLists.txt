# The meshseal filter plugin for an installed MeshLab 2020.09 (Debian's meshlab package).
# Normally driven by make-prefix.sh; by hand:
#   cmake -S plugins/meshlab -B build -DMESHLAB_SOURCE=/path/to/meshlab-2020.09 \
#         -DMESHSEAL_LIBRARY=$CARGO_TARGET_DIR/release/libmeshseal.a
#   cmake --build build        # -> build/libfilter_meshseal.so
# Only this plugin is compiled: MeshLab's classes come from the installed
# libmeshlab-common.so, so the ABI must match it: MESHLAB_SCALAR=float, gnu++14,
# the headers of the same MeshLab version (src/ and vcglib/ of its source).
cmake_minimum_required(VERSION 3.16)
project(filter_meshseal LANGUAGES CXX)

get_filename_component(MESHSEAL_REPO "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
set(MESHLAB_SOURCE "" CACHE PATH "MeshLab source tree of the installed version (with src/ and vcglib/)")
set(MESHLAB_COMMON "/usr/lib/x86_64-linux-gnu/meshlab/libmeshlab-common.so" CACHE FILEPATH "the installed libmeshlab-common.so")
set(MESHSEAL_LIBRARY "" CACHE FILEPATH "libmeshseal.a (linked statically into the plugin)")
foreach(_f "${MESHLAB_SOURCE}/src/common/interfaces.h" "${MESHLAB_SOURCE}/vcglib/vcg/complex/complex.h" "${MESHLAB_COMMON}" "${MESHSEAL_LIBRARY}")
  if(NOT EXISTS "${_f}")
    message(FATAL_ERROR "missing ${_f} (set MESHLAB_SOURCE, MESHLAB_COMMON, MESHSEAL_LIBRARY)")
  endif()
endforeach()

set(CMAKE_CXX_STANDARD 14)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS ON)  # -std=gnu++14, as Debian built MeshLab
set(CMAKE_AUTOMOC ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

find_package(Qt5 COMPONENTS Core Gui Widgets OpenGL Xml REQUIRED)
find_package(Threads REQUIRED)
find_path(EIGEN3_INCLUDE Eigen/Core PATH_SUFFIXES eigen3 REQUIRED)
find_path(GLEW_INCLUDE GL/glew.h REQUIRED)

add_library(filter_meshseal MODULE filter_meshseal.cpp filter_meshseal.h "${MESHSEAL_REPO}/include/meshseal_vcg.hpp")
target_compile_definitions(filter_meshseal PRIVATE MESHLAB_SCALAR=float)
target_include_directories(filter_meshseal PRIVATE "${MESHSEAL_REPO}/include")
target_include_directories(filter_meshseal SYSTEM PRIVATE "${MESHLAB_SOURCE}/src" "${MESHLAB_SOURCE}/vcglib"
                           "${EIGEN3_INCLUDE}" "${GLEW_INCLUDE}")
target_compile_options(filter_meshseal PRIVATE -Wall -Wextra)
target_link_libraries(filter_meshseal PRIVATE "${MESHLAB_COMMON}" Qt5::OpenGL Qt5::Widgets Qt5::Gui Qt5::Xml Qt5::Core
                      "${MESHSEAL_LIBRARY}" Threads::Threads ${CMAKE_DL_LIBS} m)
# Every symbol resolved at link time; the Rust runtime inside libmeshseal.a stays private.
target_link_options(filter_meshseal PRIVATE -Wl,--no-undefined -Wl,--exclude-libs,ALL)
set_target_properties(filter_meshseal PROPERTIES PREFIX "lib" OUTPUT_NAME filter_meshseal)
