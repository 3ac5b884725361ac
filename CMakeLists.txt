# meshseal as a CMake project: builds the Rust library with cargo and exposes
#   meshseal::meshseal         the shared library (+ include/)
#   meshseal::meshseal_static  the static library (+ the system libraries Rust needs)
# for add_subdirectory() and FetchContent, and installs the library, headers, a
# relocatable CMake package and a relocatable pkg-config file (docs/C_API.md).
#
#   cmake -S . -B build -DCMAKE_INSTALL_PREFIX=/usr [-DCMAKE_INSTALL_LIBDIR=lib/x86_64-linux-gnu]
#   cmake --build build && DESTDIR=/tmp/stage cmake --install build
#   cmake --build build --target uninstall          # removes what the last install wrote
#
# Options: MESHSEAL_CARGO_TARGET_DIR (where cargo builds; default <build>/cargo),
# MESHSEAL_CARGO_FEATURES (e.g. test-panic for the C tests), MESHSEAL_INSTALL
# (default ON only for a top-level build), MESHSEAL_SPLIT_DEBUG (strip the installed
# libraries and install the shared library's debug info beside it in .debug/).
cmake_minimum_required(VERSION 3.16)

file(STRINGS "${CMAKE_CURRENT_LIST_DIR}/Cargo.toml" _meshseal_version_lines REGEX "^version *= *\"")
list(GET _meshseal_version_lines 0 _meshseal_version_line)
string(REGEX REPLACE "^version *= *\"([0-9]+\\.[0-9]+\\.[0-9]+)\".*" "\\1" _meshseal_version "${_meshseal_version_line}")
project(meshseal VERSION ${_meshseal_version} LANGUAGES C
        DESCRIPTION "Fragile watermarking for the authentication of semi-regular triangle meshes")

include(GNUInstallDirs)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  set(_meshseal_top ON)
else()
  set(_meshseal_top OFF)
endif()
option(MESHSEAL_INSTALL "Add install and uninstall rules" ${_meshseal_top})
option(MESHSEAL_SPLIT_DEBUG "Install stripped libraries, with the shared library's debug info split off" ON)
set(MESHSEAL_CARGO_TARGET_DIR "${CMAKE_CURRENT_BINARY_DIR}/cargo" CACHE PATH "cargo's target directory")
set(MESHSEAL_CARGO_FEATURES "" CACHE STRING "cargo features of the library (comma-separated)")

find_program(MESHSEAL_CARGO cargo HINTS "$ENV{HOME}/.cargo/bin" "$ENV{CARGO_HOME}/bin")
if(NOT MESHSEAL_CARGO)
  message(FATAL_ERROR "meshseal needs cargo (https://rustup.rs) to build its Rust library")
endif()

# The ABI version carried by the shared library's name: major.minor before 1.0.
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(MESHSEAL_ABI_VERSION "0.${PROJECT_VERSION_MINOR}")
else()
  set(MESHSEAL_ABI_VERSION "${PROJECT_VERSION_MAJOR}")
endif()

include("${CMAKE_CURRENT_LIST_DIR}/cmake/meshsealNames.cmake")
meshseal_names("${MESHSEAL_ABI_VERSION}" "${PROJECT_VERSION}")

# ---- cargo build (always run: cargo itself knows whether anything changed)
set(_cargo_out "${MESHSEAL_CARGO_TARGET_DIR}/release")
set(_features)
if(MESHSEAL_CARGO_FEATURES)
  set(_features --features "${MESHSEAL_CARGO_FEATURES}")
endif()
add_custom_target(meshseal_cargo
  COMMAND ${CMAKE_COMMAND} -E env CARGO_TARGET_DIR=${MESHSEAL_CARGO_TARGET_DIR}
          ${MESHSEAL_CARGO} build --release --lib ${_features}
          --manifest-path "${CMAKE_CURRENT_LIST_DIR}/Cargo.toml"
  BYPRODUCTS "${_cargo_out}/${MESHSEAL_CARGO_SHARED}" "${_cargo_out}/${MESHSEAL_CARGO_STATIC}"
  COMMENT "cargo build --release --lib ${_features}"
  USES_TERMINAL)

# ---- staged under the names the loader and the linker look for
set(_lib "${CMAKE_CURRENT_BINARY_DIR}/meshseal-lib")
set(_staged "${_lib}/${MESHSEAL_FILE_SHARED}" "${_lib}/${MESHSEAL_FILE_STATIC}")
set(_stage_cmds
  COMMAND ${CMAKE_COMMAND} -E make_directory "${_lib}"
  COMMAND ${CMAKE_COMMAND} -E copy "${_cargo_out}/${MESHSEAL_CARGO_SHARED}" "${_lib}/${MESHSEAL_FILE_SHARED}"
  COMMAND ${CMAKE_COMMAND} -E copy "${_cargo_out}/${MESHSEAL_CARGO_STATIC}" "${_lib}/${MESHSEAL_FILE_STATIC}")
set(_links)
foreach(_link IN LISTS MESHSEAL_SHARED_LINKS)
  list(APPEND _stage_cmds COMMAND ${CMAKE_COMMAND} -E create_symlink "${MESHSEAL_FILE_SHARED}" "${_lib}/${_link}")
  list(APPEND _links "${_lib}/${_link}")
endforeach()
if(MESHSEAL_CARGO_IMPLIB)
  list(APPEND _staged "${_lib}/${MESHSEAL_FILE_IMPLIB}")
  list(APPEND _stage_cmds COMMAND ${CMAKE_COMMAND} -E copy "${_cargo_out}/${MESHSEAL_CARGO_IMPLIB}" "${_lib}/${MESHSEAL_FILE_IMPLIB}")
endif()
# Stripped copies for installation, the debug info split off into a .debug file
# that gdb finds through the library's .gnu_debuglink (in .debug/ beside it).
set(_strip "${CMAKE_CURRENT_BINARY_DIR}/meshseal-install")
set(_split_debug OFF)
if(MESHSEAL_SPLIT_DEBUG AND CMAKE_OBJCOPY AND CMAKE_STRIP AND NOT WIN32 AND NOT APPLE)
  set(_split_debug ON)
  set(_dbg "${_strip}/${MESHSEAL_FILE_SHARED}.debug")
  list(APPEND _staged "${_strip}/${MESHSEAL_FILE_SHARED}" "${_strip}/${MESHSEAL_FILE_STATIC}" "${_dbg}")
  list(APPEND _stage_cmds
    COMMAND ${CMAKE_COMMAND} -E make_directory "${_strip}"
    COMMAND ${CMAKE_OBJCOPY} --only-keep-debug "${_cargo_out}/${MESHSEAL_CARGO_SHARED}" "${_dbg}"
    COMMAND ${CMAKE_STRIP} --strip-unneeded -o "${_strip}/${MESHSEAL_FILE_SHARED}" "${_cargo_out}/${MESHSEAL_CARGO_SHARED}"
    COMMAND ${CMAKE_COMMAND} -E chdir "${_strip}" ${CMAKE_OBJCOPY} --add-gnu-debuglink=${MESHSEAL_FILE_SHARED}.debug ${MESHSEAL_FILE_SHARED}
    COMMAND ${CMAKE_STRIP} --strip-debug -o "${_strip}/${MESHSEAL_FILE_STATIC}" "${_cargo_out}/${MESHSEAL_CARGO_STATIC}")
endif()
add_custom_command(OUTPUT ${_staged}
  ${_stage_cmds}
  DEPENDS "${_cargo_out}/${MESHSEAL_CARGO_SHARED}" "${_cargo_out}/${MESHSEAL_CARGO_STATIC}"
  COMMENT "Staging ${MESHSEAL_FILE_SHARED} and ${MESHSEAL_FILE_STATIC}")
add_custom_target(meshseal_stage ALL DEPENDS ${_staged})
add_dependencies(meshseal_stage meshseal_cargo)

# ---- the targets
find_package(Threads REQUIRED)
add_library(meshseal::meshseal SHARED IMPORTED GLOBAL)
set_target_properties(meshseal::meshseal PROPERTIES
  IMPORTED_LOCATION "${_lib}/${MESHSEAL_FILE_SHARED}"
  INTERFACE_INCLUDE_DIRECTORIES "${CMAKE_CURRENT_LIST_DIR}/include")
if(MESHSEAL_SONAME)
  set_target_properties(meshseal::meshseal PROPERTIES IMPORTED_SONAME "${MESHSEAL_SONAME}")
endif()
if(MESHSEAL_FILE_IMPLIB)
  set_target_properties(meshseal::meshseal PROPERTIES IMPORTED_IMPLIB "${_lib}/${MESHSEAL_FILE_IMPLIB}")
endif()
add_library(meshseal::meshseal_static STATIC IMPORTED GLOBAL)
set_target_properties(meshseal::meshseal_static PROPERTIES
  IMPORTED_LOCATION "${_lib}/${MESHSEAL_FILE_STATIC}"
  INTERFACE_INCLUDE_DIRECTORIES "${CMAKE_CURRENT_LIST_DIR}/include"
  # Threads as flags, not Threads::Threads: that imported target would be local to
  # this directory, invisible to the add_subdirectory() parent.
  INTERFACE_LINK_LIBRARIES "${CMAKE_THREAD_LIBS_INIT};${MESHSEAL_STATIC_SYSTEM_LIBS}")
add_dependencies(meshseal::meshseal meshseal_stage)
add_dependencies(meshseal::meshseal_static meshseal_stage)

# ---- installation
if(MESHSEAL_INSTALL)
  set(_cmakedir "${CMAKE_INSTALL_LIBDIR}/cmake/meshseal")
  set(_pcdir "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
  if(_split_debug)
    set(_from "${_strip}")
  else()
    set(_from "${_lib}")
  endif()
  if(WIN32)
    install(FILES "${_lib}/${MESHSEAL_FILE_SHARED}" DESTINATION "${CMAKE_INSTALL_BINDIR}")
    install(FILES "${_lib}/${MESHSEAL_FILE_IMPLIB}" DESTINATION "${CMAKE_INSTALL_LIBDIR}")
  else()
    install(PROGRAMS "${_from}/${MESHSEAL_FILE_SHARED}" DESTINATION "${CMAKE_INSTALL_LIBDIR}")
    install(FILES ${_links} DESTINATION "${CMAKE_INSTALL_LIBDIR}")
  endif()
  install(FILES "${_from}/${MESHSEAL_FILE_STATIC}" DESTINATION "${CMAKE_INSTALL_LIBDIR}")
  if(_split_debug)
    install(FILES "${_dbg}" DESTINATION "${CMAKE_INSTALL_LIBDIR}/.debug")
  endif()
  install(FILES include/meshseal.h include/meshseal_openmesh.hpp DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}")

  # Relocatable package files: every path is relative to the file's own place.
  if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}" OR IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
    message(FATAL_ERROR "meshseal: CMAKE_INSTALL_LIBDIR and CMAKE_INSTALL_INCLUDEDIR must be relative to the prefix")
  endif()
  file(RELATIVE_PATH MESHSEAL_CMAKE_TO_PREFIX "/p/${_cmakedir}" "/p")
  file(RELATIVE_PATH MESHSEAL_PC_TO_PREFIX "/p/${_pcdir}" "/p")
  string(REGEX REPLACE "/$" "" MESHSEAL_CMAKE_TO_PREFIX "${MESHSEAL_CMAKE_TO_PREFIX}")
  string(REGEX REPLACE "/$" "" MESHSEAL_PC_TO_PREFIX "${MESHSEAL_PC_TO_PREFIX}")
  set(MESHSEAL_LIBDIR "${CMAKE_INSTALL_LIBDIR}")
  set(MESHSEAL_BINDIR "${CMAKE_INSTALL_BINDIR}")
  set(MESHSEAL_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
  set(MESHSEAL_VERSION "${PROJECT_VERSION}")
  string(REPLACE ";" " " MESHSEAL_PC_PRIVATE "${MESHSEAL_PC_SYSTEM_LIBS}")
  configure_file(cmake/meshsealConfig.cmake.in meshsealConfig.cmake @ONLY)
  configure_file(cmake/meshsealConfigVersion.cmake.in meshsealConfigVersion.cmake @ONLY)
  configure_file(cmake/meshseal.pc.in meshseal.pc @ONLY)
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/meshsealConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/meshsealConfigVersion.cmake"
          DESTINATION "${_cmakedir}")
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/meshseal.pc" DESTINATION "${_pcdir}")

  if(NOT TARGET uninstall)
    configure_file(cmake/uninstall.cmake.in meshseal_uninstall.cmake @ONLY)
    add_custom_target(uninstall
      COMMAND ${CMAKE_COMMAND} -P "${CMAKE_CURRENT_BINARY_DIR}/meshseal_uninstall.cmake"
      COMMENT "Removing the files of the last install (install_manifest.txt)")
  endif()
endif()
