# The C examples (examples/c/*.c) as ctest tests, built against the committed header and the
# shared library cargo builds:
#
#   cargo build --release
#   cmake -S examples -B target/c-examples
#   cmake --build target/c-examples
#   cd target/c-examples && ctest --output-on-failure
#
# -DSPUME_LIB_DIR=<dir> links another build (default: target/release);
# -DSPUME_SANITIZE=ON builds the examples with AddressSanitizer and UBSan (the Rust library itself
# is not instrumented: ASan sees its heap through malloc, not its internals).
cmake_minimum_required(VERSION 3.14)
project(spume_c_examples C)

set(SPUME_INCLUDE_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../include")
set(SPUME_LIB_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../target/release"
    CACHE PATH "Directory holding libspume.so (cargo build [--release] output)")
option(SPUME_SANITIZE "Build the examples with -fsanitize=address,undefined" OFF)

get_filename_component(SPUME_LIB_DIR "${SPUME_LIB_DIR}" ABSOLUTE)
set(SPUME_LIBRARY "${SPUME_LIB_DIR}/libspume.so")
if(NOT EXISTS "${SPUME_LIBRARY}")
  message(FATAL_ERROR "${SPUME_LIBRARY} not found: run `cargo build --release` first, or pass "
                      "-DSPUME_LIB_DIR=<dir with libspume.so>")
endif()

add_library(spume SHARED IMPORTED)
set_target_properties(spume PROPERTIES
  IMPORTED_LOCATION "${SPUME_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${SPUME_INCLUDE_DIR}")

set(SPUME_EXAMPLES hello_foam camera_conventions error_handling moving_solids host_water
    numerical_guard checkpoint)

enable_testing()
foreach(example IN LISTS SPUME_EXAMPLES)
  add_executable(${example} c/${example}.c)
  set_target_properties(${example} PROPERTIES
    C_STANDARD 99
    C_STANDARD_REQUIRED ON
    C_EXTENSIONS OFF
    BUILD_RPATH "${SPUME_LIB_DIR}")
  target_compile_options(${example} PRIVATE -Wall -Wextra -Werror -pedantic)
  target_link_libraries(${example} PRIVATE spume m)
  if(SPUME_SANITIZE)
    # -fno-sanitize-recover: a UBSan report fails the test instead of scrolling past.
    target_compile_options(${example} PRIVATE
      -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
    target_link_options(${example} PRIVATE -fsanitize=address,undefined)
  endif()

  add_test(NAME ${example} COMMAND ${example})
  set_tests_properties(${example} PROPERTIES TIMEOUT 600)
  if(SPUME_SANITIZE)
    set_tests_properties(${example} PROPERTIES ENVIRONMENT
      "ASAN_OPTIONS=detect_leaks=1;UBSAN_OPTIONS=print_stacktrace=1")
  endif()
endforeach()

# dlopen_threads loads the library itself (dlopen), so it is not linked against it.
find_package(Threads REQUIRED)
add_executable(dlopen_threads c/dlopen_threads.c)
set_target_properties(dlopen_threads PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(dlopen_threads PRIVATE -Wall -Wextra -Werror -pedantic)
target_include_directories(dlopen_threads PRIVATE "${SPUME_INCLUDE_DIR}")
target_compile_definitions(dlopen_threads PRIVATE SPUME_LIBRARY_PATH="${SPUME_LIBRARY}")
target_link_libraries(dlopen_threads PRIVATE ${CMAKE_DL_LIBS} Threads::Threads)
if(SPUME_SANITIZE)
  target_compile_options(dlopen_threads PRIVATE
    -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  target_link_options(dlopen_threads PRIVATE -fsanitize=address,undefined)
endif()
add_test(NAME dlopen_threads COMMAND dlopen_threads)
set_tests_properties(dlopen_threads PROPERTIES TIMEOUT 600)
if(SPUME_SANITIZE)
  set_tests_properties(dlopen_threads PROPERTIES ENVIRONMENT
    "ASAN_OPTIONS=detect_leaks=1;UBSAN_OPTIONS=print_stacktrace=1")
endif()
