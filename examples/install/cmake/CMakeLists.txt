# A C project that uses an installed spume through its CMake package (examples/c/hello_foam.c):
#
#   cargo cinstall --release --prefix=$PREFIX --libdir=$PREFIX/lib
#   cmake -S examples/install/cmake -B build -DCMAKE_PREFIX_PATH=$PREFIX
#   cmake --build build && ./build/hello_foam
#
# The executable gets the library's directory as its build RPATH (CMake does that for imported
# libraries given by path), so it runs without LD_LIBRARY_PATH.
cmake_minimum_required(VERSION 3.14)
project(spume_install_cmake C)

find_package(spume 0.1 CONFIG REQUIRED)
message(STATUS "spume ${spume_VERSION} from ${spume_DIR}")

add_executable(hello_foam ../../c/hello_foam.c)
set_target_properties(hello_foam PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(hello_foam PRIVATE -Wall -Wextra -Werror -pedantic)
target_link_libraries(hello_foam PRIVATE spume::spume m)
