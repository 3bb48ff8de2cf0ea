# The spume CMake package, installed by `cargo cinstall` as LIBDIR/cmake/spume/spumeConfig.cmake
# (with spumeConfigVersion.cmake beside it). It gives the imported target spume::spume: the shared
# library LIBDIR/libspume.so (SONAME libspume.so.0) and the header directory PREFIX/include/spume,
# so that `#include "spume.h"` works (as with `pkg-config --cflags spume`).
#
#   find_package(spume 0.1 CONFIG REQUIRED)
#   target_link_libraries(my_app PRIVATE spume::spume)
#
# Everything is found from this file's own place, so the prefix can be moved (DESTDIR, packages).

get_filename_component(_spume_libdir "${CMAKE_CURRENT_LIST_DIR}/../.." ABSOLUTE)
get_filename_component(_spume_prefix "${_spume_libdir}/.." ABSOLUTE)
set(_spume_library "${_spume_libdir}/libspume.so")
set(_spume_include "${_spume_prefix}/include/spume")

if(NOT EXISTS "${_spume_library}" OR NOT EXISTS "${_spume_include}/spume.h")
  set(spume_FOUND FALSE)
  set(spume_NOT_FOUND_MESSAGE
      "spume's CMake package in ${CMAKE_CURRENT_LIST_DIR} expects ${_spume_library} and "
      "${_spume_include}/spume.h: install with `cargo cinstall --prefix=PREFIX --libdir=PREFIX/lib`")
  unset(_spume_libdir)
  unset(_spume_prefix)
  unset(_spume_library)
  unset(_spume_include)
  return()
endif()

if(NOT TARGET spume::spume)
  add_library(spume::spume SHARED IMPORTED)
  set_target_properties(spume::spume PROPERTIES
    IMPORTED_LOCATION "${_spume_library}"
    IMPORTED_SONAME "libspume.so.0"
    INTERFACE_INCLUDE_DIRECTORIES "${_spume_include}")
endif()

set(spume_INCLUDE_DIRS "${_spume_include}")
set(spume_LIBRARIES spume::spume)
unset(_spume_libdir)
unset(_spume_prefix)
unset(_spume_library)
unset(_spume_include)
