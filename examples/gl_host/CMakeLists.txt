# gl_host: spume in a GLFW window with OpenGL 3.3 (main.c). Its own project, so the C examples in
# examples/CMakeLists.txt build without GLFW. Debian: apt-get install libglfw3-dev libgl-dev.
#
#   cargo build --release
#   cmake -S examples/gl_host -B target/gl-host -DCMAKE_BUILD_TYPE=Release
#   cmake --build target/gl-host
#   target/gl-host/gl_host                   # a window; Esc quits
#   xvfb-run -a -s "-screen 0 1024x768x24" target/gl-host/gl_host --frames 60 \
#     --screenshot target/gl_host.png --check  # headless (Mesa's llvmpipe), as CI runs it
#
# -DSPUME_LIB_DIR=<dir> links another build (default: target/release). GL functions are loaded
# through glfwGetProcAddress, so nothing links libGL; GL/glcorearb.h (libgl-dev) gives their types.
cmake_minimum_required(VERSION 3.14)
project(spume_gl_host C)

set(SPUME_INCLUDE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../../include")
set(SPUME_LIB_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../../target/release"
    CACHE PATH "Directory holding libspume.so (cargo build [--release] output)")
get_filename_component(SPUME_LIB_DIR "${SPUME_LIB_DIR}" ABSOLUTE)
set(SPUME_LIBRARY "${SPUME_LIB_DIR}/libspume.so")
if(NOT EXISTS "${SPUME_LIBRARY}")
  message(FATAL_ERROR "${SPUME_LIBRARY} not found: run `cargo build --release` first, or pass "
                      "-DSPUME_LIB_DIR=<dir with libspume.so>")
endif()

find_package(glfw3 3.3 REQUIRED) # libglfw3-dev
find_path(GLCOREARB_INCLUDE_DIR GL/glcorearb.h) # libgl-dev
if(NOT GLCOREARB_INCLUDE_DIR)
  message(FATAL_ERROR "GL/glcorearb.h not found (Debian: apt-get install libgl-dev)")
endif()

add_library(spume SHARED IMPORTED)
set_target_properties(spume PROPERTIES
  IMPORTED_LOCATION "${SPUME_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${SPUME_INCLUDE_DIR}")

add_executable(gl_host main.c png.c)
set_target_properties(gl_host PROPERTIES
  C_STANDARD 99
  C_STANDARD_REQUIRED ON
  C_EXTENSIONS OFF
  BUILD_RPATH "${SPUME_LIB_DIR}")
target_include_directories(gl_host PRIVATE "${GLCOREARB_INCLUDE_DIR}")
target_compile_options(gl_host PRIVATE -Wall -Wextra -Werror -pedantic)
target_link_libraries(gl_host PRIVATE spume glfw m)
