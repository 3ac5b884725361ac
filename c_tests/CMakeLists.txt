# C and C++ tests of the meshseal C ABI.
#
#   cmake -S c_tests -B build/c_tests [-DMESHSEAL_SANITIZE=ON] [-DMESHSEAL_MESHES=/path/to/meshes]
#         [-DMESHSEAL_VCGLIB=/path/to/vcglib]   (builds the vcglib harness, label `vcg`)
#   cmake --build build/c_tests && ctest --test-dir build/c_tests --output-on-failure
#
# The library comes from the repository's top-level CMakeLists.txt
# (add_subdirectory: cargo builds it, with the cargo feature test-panic that the
# panic-boundary tests need, into <MESHSEAL_CARGO_TARGET_DIR>/test-panic so that
# the production build in the target directory is never replaced by it).
# Labels: `c`, `openmesh`, `vcg`, `valgrind` (the C tests under valgrind memcheck;
# only without sanitizers): e.g. `ctest -L valgrind` or `ctest -LE valgrind`.
cmake_minimum_required(VERSION 3.16)
project(meshseal_c_tests LANGUAGES C CXX)
enable_testing()

get_filename_component(MESHSEAL_REPO "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)

if(DEFINED ENV{CARGO_TARGET_DIR} AND NOT "$ENV{CARGO_TARGET_DIR}" STREQUAL "")
  set(_default_target "$ENV{CARGO_TARGET_DIR}")
else()
  set(_default_target "${MESHSEAL_REPO}/target")
endif()
set(MESHSEAL_TEST_TARGET_DIR "${_default_target}" CACHE PATH "cargo's target directory (of the CLI; the test library goes to <it>/test-panic)")
option(MESHSEAL_SANITIZE "Build the tests with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MESHSEAL_OPENMESH "Build the OpenMesh harness (needs libopenmesh-dev)" ON)

if(DEFINED ENV{MESHSEAL_MESHES} AND NOT "$ENV{MESHSEAL_MESHES}" STREQUAL "")
  set(_default_meshes "$ENV{MESHSEAL_MESHES}")
else()
  get_filename_component(_default_meshes "${MESHSEAL_REPO}/../shared/meshes" ABSOLUTE)
endif()
set(MESHSEAL_MESHES "${_default_meshes}" CACHE PATH "Directory of semi-regular test meshes for the OpenMesh harness")

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

# ---- the library, with meshseal_test_panic()
set(MESHSEAL_CARGO_TARGET_DIR "${MESHSEAL_TEST_TARGET_DIR}/test-panic" CACHE PATH "" FORCE)
set(MESHSEAL_CARGO_FEATURES test-panic CACHE STRING "" FORCE)
add_subdirectory("${MESHSEAL_REPO}" meshseal)
set(_cargo_out "${MESHSEAL_TEST_TARGET_DIR}/release")
find_package(Threads REQUIRED)

# ---- flags
set(_warn_c -Wall -Wextra -Wpedantic -Werror -Wno-unused-function)
set(_warn_cxx -Wall -Wextra -Werror -Wno-maybe-uninitialized)
set(_san_flags)
set(_san_compile_flags)
if(MESHSEAL_SANITIZE)
  set(_san_flags -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  # -O1 (what the AddressSanitizer docs advise) and line tables only: the
  # OpenMesh harness compiles in 18 s instead of 44 s at -O2 -g, and reports
  # keep file:line.
  set(_san_compile_flags -O1 -g1)
endif()
set(_san_env "ASAN_OPTIONS=detect_leaks=1:abort_on_error=0:halt_on_error=1"
             "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1"
             "RUST_BACKTRACE=0")

function(meshseal_test_target name)
  target_compile_definitions(${name} PRIVATE MESHSEAL_TEST_PANIC)
  target_compile_options(${name} PRIVATE ${_san_flags} ${_san_compile_flags})
  target_link_options(${name} PRIVATE ${_san_flags})
endfunction()

# ---- the C test, against the shared and the static library
foreach(kind IN ITEMS shared static)
  set(t test_c_api_${kind})
  add_executable(${t} test_c_api.c)
  target_include_directories(${t} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_compile_options(${t} PRIVATE ${_warn_c})
  if(kind STREQUAL "shared")
    target_link_libraries(${t} PRIVATE meshseal::meshseal Threads::Threads m)
  else()
    target_link_libraries(${t} PRIVATE meshseal::meshseal_static Threads::Threads m)
  endif()
  meshseal_test_target(${t})
  add_test(NAME c_api_${kind} COMMAND ${t})
  set_tests_properties(c_api_${kind} PROPERTIES LABELS "c" ENVIRONMENT "${_san_env}")
endforeach()

# ---- the conventions test, in C99 -pedantic (the header's stated standard)
add_executable(test_conventions test_conventions.c)
set_target_properties(test_conventions PROPERTIES C_STANDARD 99)
target_include_directories(test_conventions PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
target_compile_options(test_conventions PRIVATE ${_warn_c})
target_link_libraries(test_conventions PRIVATE meshseal::meshseal m)
meshseal_test_target(test_conventions)
add_test(NAME c_conventions COMMAND test_conventions)
set_tests_properties(c_conventions PROPERTIES LABELS "c" ENVIRONMENT "${_san_env}")

# ---- connectivity damage (a flipped edge, a deleted face), settings_mismatch, region damage codes
add_executable(test_damage test_damage.c)
target_include_directories(test_damage PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
target_compile_options(test_damage PRIVATE ${_warn_c})
target_link_libraries(test_damage PRIVATE meshseal::meshseal m)
meshseal_test_target(test_damage)
add_test(NAME c_damage COMMAND test_damage)
set_tests_properties(c_damage PROPERTIES LABELS "c" ENVIRONMENT "${_san_env}")

# ---- the header refuses C89 with a clear message (it needs C99)
add_test(NAME header_refuses_c89
  COMMAND ${CMAKE_C_COMPILER} -std=c89 -pedantic -fsyntax-only -I "${MESHSEAL_REPO}/include"
          -x c "${CMAKE_CURRENT_SOURCE_DIR}/common/include_header.c")
set_tests_properties(header_refuses_c89 PROPERTIES LABELS "c" PASS_REGULAR_EXPRESSION "meshseal.h needs C99 or later")

# ---- the C tests under valgrind memcheck (not combinable with ASan)
find_program(VALGRIND valgrind)
if(VALGRIND AND NOT MESHSEAL_SANITIZE)
  foreach(t IN ITEMS test_c_api_shared test_conventions test_damage)
    add_test(NAME ${t}_valgrind
      COMMAND ${VALGRIND} --tool=memcheck --error-exitcode=1 --leak-check=full
              --show-leak-kinds=definite,indirect,possible --errors-for-leak-kinds=definite,indirect,possible
              --track-origins=yes $<TARGET_FILE:${t}>)
    set_tests_properties(${t}_valgrind PROPERTIES LABELS "valgrind" ENVIRONMENT "RUST_BACKTRACE=0")
  endforeach()
elseif(NOT VALGRIND)
  message(STATUS "valgrind not found: no c_api_valgrind test")
endif()

# ---- the OpenMesh harness
if(MESHSEAL_OPENMESH)
  find_package(OpenMesh REQUIRED CONFIG)
  add_executable(openmesh_harness openmesh_harness.cpp)
  target_include_directories(openmesh_harness PRIVATE "${MESHSEAL_REPO}/include")
  target_compile_options(openmesh_harness PRIVATE ${_warn_cxx})
  target_compile_definitions(openmesh_harness PRIVATE _USE_MATH_DEFINES)
  target_link_libraries(openmesh_harness PRIVATE meshseal::meshseal OpenMeshCore OpenMeshTools)
  meshseal_test_target(openmesh_harness)
  set(_out "${CMAKE_BINARY_DIR}/harness_out")

  add_test(NAME openmesh_synthetic COMMAND openmesh_harness "${_out}" --synthetic)
  set_tests_properties(openmesh_synthetic PROPERTIES LABELS "openmesh" ENVIRONMENT "${_san_env}")
  add_test(NAME openmesh_adapter COMMAND openmesh_harness "${_out}" --adapter)
  set_tests_properties(openmesh_adapter PROPERTIES LABELS "openmesh" ENVIRONMENT "${_san_env}")

  # File round trips with the command-line tool (built by scripts/ctest.sh).
  set(MESHSEAL_CLI "${_cargo_out}/meshseal" CACHE FILEPATH "the meshseal command-line tool")
  set(_cli_meshes "${MESHSEAL_MESHES}/wtt_cut_ico_645.off" "${MESHSEAL_MESHES}/wtt_bunny_16386.off")
  if(EXISTS "${MESHSEAL_CLI}" AND EXISTS "${MESHSEAL_MESHES}/wtt_cut_ico_645.off")
    add_test(NAME openmesh_cli_round_trip COMMAND openmesh_harness "${_out}" --cli "${MESHSEAL_CLI}" ${_cli_meshes})
    set_tests_properties(openmesh_cli_round_trip PROPERTIES LABELS "openmesh" ENVIRONMENT "${_san_env}")
  else()
    message(STATUS "No meshseal CLI at ${MESHSEAL_CLI} or no shared meshes: the CLI round trip is not tested")
  endif()

  file(GLOB _meshes "${MESHSEAL_MESHES}/*.off" "${MESHSEAL_MESHES}/*.obj" "${MESHSEAL_MESHES}/*.ply")
  list(SORT _meshes)
  if(_meshes)
    # Saving with OpenMesh's default write_mesh (6 digits) and write_sealed() (issue 17).
    # Every shared mesh in the plain build (about 35 s of CPU, refusals
    # included); under the sanitizers the two smallest, which seal at every
    # precision (wtt_bunny_16386, refused at digits:6 after trying each level,
    # took 60 s there).
    set(_text_meshes ${_meshes})
    if(MESHSEAL_SANITIZE)
      set(_text_meshes "${MESHSEAL_MESHES}/wtt_torus_192.off" "${MESHSEAL_MESHES}/wtt_cut_ico_645.off")
    endif()
    # One test per mesh, so that ctest -j runs them side by side (one test of
    # every mesh took 84 s, the longest of the plain suite).
    foreach(m IN LISTS _text_meshes)
      get_filename_component(_n "${m}" NAME_WE)
      add_test(NAME openmesh_text_${_n} COMMAND openmesh_harness "${_out}" --text "${m}")
      set_tests_properties(openmesh_text_${_n} PROPERTIES LABELS "openmesh" ENVIRONMENT "${_san_env}" TIMEOUT 600)
    endforeach()
    foreach(m IN LISTS _meshes)
      get_filename_component(_n "${m}" NAME_WE)
      add_test(NAME openmesh_${_n} COMMAND openmesh_harness "${_out}" "${m}")
      set_tests_properties(openmesh_${_n} PROPERTIES LABELS "openmesh" ENVIRONMENT "${_san_env}" TIMEOUT 300)
    endforeach()
  else()
    message(STATUS "No meshes in ${MESHSEAL_MESHES}: the shared-mesh test will report SKIPPED")
    add_test(NAME openmesh_shared_meshes COMMAND openmesh_harness "${_out}" --dir "${MESHSEAL_MESHES}")
    set_tests_properties(openmesh_shared_meshes PROPERTIES LABELS "openmesh" SKIP_RETURN_CODE 77
                         ENVIRONMENT "${_san_env}")
  endif()
endif()

# ---- the vcglib harness (include/meshseal_vcg.hpp), when a vcglib source tree is given:
# -DMESHSEAL_VCGLIB=/path/to/vcglib (plugins/meshlab/make-prefix.sh fetches MeshLab's).
set(MESHSEAL_VCGLIB "" CACHE PATH "vcglib source tree; builds the vcglib harness when set")
if(MESHSEAL_VCGLIB)
  if(NOT EXISTS "${MESHSEAL_VCGLIB}/vcg/complex/complex.h")
    message(FATAL_ERROR "MESHSEAL_VCGLIB=${MESHSEAL_VCGLIB} is not a vcglib source tree")
  endif()
  find_path(MESHSEAL_EIGEN3 Eigen/Core PATH_SUFFIXES eigen3 HINTS "${MESHSEAL_VCGLIB}/eigenlib")
  if(NOT MESHSEAL_EIGEN3)
    message(FATAL_ERROR "vcglib needs Eigen (apt-get install libeigen3-dev)")
  endif()
  add_executable(vcg_harness vcg_harness.cpp "${MESHSEAL_VCGLIB}/wrap/ply/plylib.cpp")
  set_source_files_properties("${MESHSEAL_VCGLIB}/wrap/ply/plylib.cpp" PROPERTIES COMPILE_OPTIONS "-w")
  target_include_directories(vcg_harness PRIVATE "${MESHSEAL_REPO}/include" "${CMAKE_CURRENT_SOURCE_DIR}")
  target_include_directories(vcg_harness SYSTEM PRIVATE "${MESHSEAL_VCGLIB}" "${MESHSEAL_EIGEN3}")
  target_compile_options(vcg_harness PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${_warn_cxx}>)
  target_link_libraries(vcg_harness PRIVATE meshseal::meshseal)
  meshseal_test_target(vcg_harness)
  set(_vcg_out "${CMAKE_BINARY_DIR}/vcg_out")
  file(MAKE_DIRECTORY "${_vcg_out}")
  add_test(NAME vcg_synthetic COMMAND vcg_harness "${_vcg_out}" --synthetic)
  set_tests_properties(vcg_synthetic PROPERTIES LABELS "vcg" ENVIRONMENT "${_san_env}" TIMEOUT 300)
  foreach(_m wtt_cut_ico_645 wtt_bunny_16386 wtt_torus_192)
    if(EXISTS "${MESHSEAL_MESHES}/${_m}.off")
      add_test(NAME vcg_${_m} COMMAND vcg_harness "${_vcg_out}" "${MESHSEAL_MESHES}/${_m}.off")
      set_tests_properties(vcg_${_m} PROPERTIES LABELS "vcg" ENVIRONMENT "${_san_env}" TIMEOUT 300)
    endif()
  endforeach()
endif()
