# File names of the meshseal libraries per platform, shared by CMakeLists.txt and
# (through configure_file) the installed meshsealConfig.cmake.
#
#   meshseal_names(ABI VERSION) sets, in the caller's scope:
#   MESHSEAL_CARGO_SHARED / _STATIC / _IMPLIB   what cargo writes in target/release
#   MESHSEAL_FILE_SHARED / _STATIC / _IMPLIB    the installed (and staged) names
#   MESHSEAL_SHARED_LINKS                       symlinks to MESHSEAL_FILE_SHARED
#   MESHSEAL_SONAME                             what the loader looks for (ELF, macOS)
#   MESHSEAL_STATIC_SYSTEM_LIBS, MESHSEAL_PC_SYSTEM_LIBS  what the static library needs
#
# Linux/ELF: libmeshseal.so.X.Y.Z, soname libmeshseal.so.ABI, dev link libmeshseal.so.
# macOS: libmeshseal.ABI.dylib (install name @rpath/libmeshseal.ABI.dylib, set by
#   build.rs), dev link libmeshseal.dylib. Windows (MSVC): meshseal.dll in bin/,
#   its import library meshseal.dll.lib and the static meshseal.lib in lib/.
# Only Linux is built and tested by CI.
function(meshseal_names abi version)
  if(WIN32)
    set(cargo_shared meshseal.dll)
    set(cargo_static meshseal.lib)
    set(cargo_implib meshseal.dll.lib)
    set(file_shared meshseal.dll)
    set(file_static meshseal.lib)
    set(file_implib meshseal.dll.lib)
    set(links "")
    set(soname "")
    set(sys "kernel32;advapi32;ntdll;userenv;ws2_32;bcrypt")
    set(pc "-lkernel32 -ladvapi32 -lntdll -luserenv -lws2_32 -lbcrypt")
  elseif(APPLE)
    set(cargo_shared libmeshseal.dylib)
    set(cargo_static libmeshseal.a)
    set(cargo_implib "")
    set(file_shared libmeshseal.${abi}.dylib)
    set(file_static libmeshseal.a)
    set(file_implib "")
    set(links libmeshseal.dylib)
    set(soname "@rpath/libmeshseal.${abi}.dylib")
    set(sys "-framework Security;-framework CoreFoundation;iconv")
    set(pc "-framework Security -framework CoreFoundation -liconv")
  else()
    set(cargo_shared libmeshseal.so)
    set(cargo_static libmeshseal.a)
    set(cargo_implib "")
    set(file_shared libmeshseal.so.${version})
    set(file_static libmeshseal.a)
    set(file_implib "")
    set(links libmeshseal.so.${abi} libmeshseal.so)
    set(soname libmeshseal.so.${abi})
    set(sys "${CMAKE_DL_LIBS};m;rt;util")
    set(pc "-lpthread -ldl -lm -lrt -lutil")
  endif()
  set(MESHSEAL_CARGO_SHARED "${cargo_shared}" PARENT_SCOPE)
  set(MESHSEAL_CARGO_STATIC "${cargo_static}" PARENT_SCOPE)
  set(MESHSEAL_CARGO_IMPLIB "${cargo_implib}" PARENT_SCOPE)
  set(MESHSEAL_FILE_SHARED "${file_shared}" PARENT_SCOPE)
  set(MESHSEAL_FILE_STATIC "${file_static}" PARENT_SCOPE)
  set(MESHSEAL_FILE_IMPLIB "${file_implib}" PARENT_SCOPE)
  set(MESHSEAL_SHARED_LINKS "${links}" PARENT_SCOPE)
  set(MESHSEAL_SONAME "${soname}" PARENT_SCOPE)
  set(MESHSEAL_STATIC_SYSTEM_LIBS "${sys}" PARENT_SCOPE)
  set(MESHSEAL_PC_SYSTEM_LIBS "${pc}" PARENT_SCOPE)
endfunction()
