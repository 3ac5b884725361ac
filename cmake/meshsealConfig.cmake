# CMake package configuration of meshseal, installed by cmake/install.sh into
# PREFIX/lib/cmake/meshseal/. Relocatable: paths are relative to this file.
#
#   find_package(meshseal 0.1 CONFIG REQUIRED)            # meshseal::meshseal (shared)
#   find_package(meshseal CONFIG REQUIRED COMPONENTS static) # also meshseal::meshseal_static
#
# Both targets carry the include directory (meshseal.h, meshseal_openmesh.hpp).
# The static one also links the system libraries the Rust runtime needs.

get_filename_component(_meshseal_prefix "${CMAKE_CURRENT_LIST_DIR}/../../.." ABSOLUTE)
set(_meshseal_libdir "${_meshseal_prefix}/lib")
set(_meshseal_incdir "${_meshseal_prefix}/include")

if(NOT EXISTS "${_meshseal_incdir}/meshseal.h" OR NOT EXISTS "${_meshseal_libdir}/libmeshseal.so.0")
  set(meshseal_FOUND FALSE)
  set(meshseal_NOT_FOUND_MESSAGE "meshseal: ${_meshseal_incdir}/meshseal.h or ${_meshseal_libdir}/libmeshseal.so.0 is missing")
  return()
endif()

if(NOT TARGET meshseal::meshseal)
  add_library(meshseal::meshseal SHARED IMPORTED)
  set_target_properties(meshseal::meshseal PROPERTIES
    IMPORTED_LOCATION "${_meshseal_libdir}/libmeshseal.so.0"
    IMPORTED_SONAME "libmeshseal.so.0"
    INTERFACE_INCLUDE_DIRECTORIES "${_meshseal_incdir}")
endif()

set(meshseal_static_FOUND FALSE)
if(EXISTS "${_meshseal_libdir}/libmeshseal.a")
  set(meshseal_static_FOUND TRUE)
  if(NOT TARGET meshseal::meshseal_static)
    include(CMakeFindDependencyMacro)
    find_dependency(Threads)
    add_library(meshseal::meshseal_static STATIC IMPORTED)
    set_target_properties(meshseal::meshseal_static PROPERTIES
      IMPORTED_LOCATION "${_meshseal_libdir}/libmeshseal.a"
      INTERFACE_INCLUDE_DIRECTORIES "${_meshseal_incdir}"
      INTERFACE_LINK_LIBRARIES "Threads::Threads;${CMAKE_DL_LIBS};m;rt;util")
  endif()
endif()
set(meshseal_shared_FOUND TRUE)

foreach(_c IN LISTS meshseal_FIND_COMPONENTS)
  if(NOT meshseal_${_c}_FOUND)
    if(meshseal_FIND_REQUIRED_${_c})
      set(meshseal_FOUND FALSE)
      set(meshseal_NOT_FOUND_MESSAGE "meshseal: component '${_c}' is not available (known: shared, static)")
    endif()
  endif()
endforeach()

set(meshseal_INCLUDE_DIRS "${_meshseal_incdir}")
set(meshseal_LIBRARIES meshseal::meshseal)
unset(_c)
unset(_meshseal_prefix)
unset(_meshseal_libdir)
unset(_meshseal_incdir)
