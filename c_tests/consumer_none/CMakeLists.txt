# Configure-only checks of the installed CMake package (no compiler needed):
# - the shared target is usable from a LANGUAGES NONE project (only the static
#   component needs Threads, hence a language);
# - version requests: ranges are judged by both ends, plain requests by the ABI.
#   cmake -S c_tests/consumer_none -B build/none -DCMAKE_PREFIX_PATH=LIBDIR/cmake/meshseal \
#         -DMESHSEAL_EXPECT_VERSION=X.Y.Z
# (without an enabled language CMake does not search <prefix>/lib*/cmake/, so the
# package directory itself is named).
cmake_minimum_required(VERSION 3.19)
project(meshseal_consumer_none LANGUAGES NONE)

function(expect_version request want)
  unset(meshseal_DIR CACHE)
  find_package(meshseal ${request} CONFIG QUIET)
  if(want AND NOT meshseal_FOUND)
    message(FATAL_ERROR "find_package(meshseal ${request}) rejected meshseal")
  elseif(NOT want AND meshseal_FOUND)
    message(FATAL_ERROR "find_package(meshseal ${request}) accepted meshseal ${meshseal_VERSION}")
  endif()
  message(STATUS "find_package(meshseal ${request}): found=${meshseal_FOUND} (as expected)")
endfunction()

set(_v "${MESHSEAL_EXPECT_VERSION}")  # the installed version, e.g. 0.1.0
string(REGEX MATCH "^([0-9]+)\\.([0-9]+)\\.([0-9]+)" _ "${_v}")
set(_maj ${CMAKE_MATCH_1})
set(_min ${CMAKE_MATCH_2})
math(EXPR _next_min "${_min} + 1")
math(EXPR _next_maj "${_maj} + 1")
expect_version("${_maj}.${_min}" TRUE)
expect_version("${_v}" TRUE)
expect_version("${_maj}.${_next_min}" FALSE)                 # a newer minor (0.x: another ABI)
expect_version("${_next_maj}.0" FALSE)
expect_version("0.0.1...${_maj}.${_next_min}" TRUE)         # a range that holds it, lower end older
expect_version("0.0.1...<${_maj}.${_min}" FALSE)            # a range that ends before it
expect_version("${_maj}.${_min}...<${_maj}.${_next_min}" TRUE)
expect_version("${_maj}.${_next_min}...${_next_maj}.0" FALSE) # a range that starts after it

find_package(meshseal "${_maj}.${_min}" CONFIG REQUIRED)
if(NOT TARGET meshseal::meshseal OR TARGET meshseal::meshseal_static)
  message(FATAL_ERROR "expected meshseal::meshseal and, without COMPONENTS static, no static target")
endif()
get_target_property(_loc meshseal::meshseal IMPORTED_LOCATION)
if(NOT EXISTS "${_loc}")
  message(FATAL_ERROR "meshseal::meshseal points at ${_loc}, which does not exist")
endif()
message(STATUS "LANGUAGES NONE consumer: meshseal::meshseal at ${_loc}")
