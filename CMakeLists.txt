cmake_minimum_required(VERSION 3.25)
project(mpscave VERSION 0.1.0 LANGUAGES CXX)

# mpscave: MPS water simulation feeding a surface reconstructor and a CAVE/HMD renderer.
# Layers (see README.md): sim -> render -> vr -> app. Only what exists is built.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MPSCAVE_WERROR "Treat warnings as errors (CI)" OFF)
option(MPSCAVE_BUILD_TESTS "Build the test suite" ON)
option(MPSCAVE_BUILD_BENCH "Build the benchmark programs" ON)
set(MPSCAVE_SANITIZE "" CACHE STRING "Sanitizers to build with: address,undefined or thread")
option(MPSCAVE_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; the fuzz preset, scripts/fuzz)" OFF)

# One INTERFACE target carries the project's warning flags.
add_library(mpscave_warnings INTERFACE)
target_compile_options(mpscave_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                                  -Wold-style-cast -Wcast-align -Wunused -Woverloaded-virtual)
if(MPSCAVE_WERROR)
  target_compile_options(mpscave_warnings INTERFACE -Werror)
endif()
if(MPSCAVE_SANITIZE)
  add_compile_options(-fsanitize=${MPSCAVE_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${MPSCAVE_SANITIZE})
  if(MPSCAVE_SANITIZE MATCHES "thread")
    set(MPSCAVE_TSAN ON)  # tests/CMakeLists.txt: the preset's ITT collector and longer test limits
    # TBB's headers announce spawns, task ends and waits to the ITT collector of tests/tsan.
    add_compile_definitions(TBB_USE_PROFILING_TOOLS=2)
  endif()
endif()
if(MPSCAVE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MPSCAVE_FUZZ needs clang++ (libFuzzer): use the fuzz preset")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)  # coverage in the libraries the targets call
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)
# SuiteSparse 5.12 has no CMake package: find CHOLMOD by hand (debian-notes.md).
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
add_library(SuiteSparse::cholmod UNKNOWN IMPORTED)
set_target_properties(SuiteSparse::cholmod PROPERTIES IMPORTED_LOCATION "${CHOLMOD_LIBRARY}"
                                                      INTERFACE_INCLUDE_DIRECTORIES "${CHOLMOD_INCLUDE_DIR}")

add_subdirectory(sim)
add_subdirectory(render)
add_subdirectory(vr)
add_subdirectory(app)

if(MPSCAVE_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(MPSCAVE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MPSCAVE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
