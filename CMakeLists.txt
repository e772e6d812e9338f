cmake_minimum_required(VERSION 3.22)
project(navbridge VERSION 0.1.0 LANGUAGES CXX)

# navbridge: discrete VLN agents on an embodied robot body. See README.md and docs/.

option(NAVBRIDGE_BUILD_TESTS "Build the GoogleTest suites" ON)
option(NAVBRIDGE_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(NAVBRIDGE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(NAVBRIDGE_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(NAVBRIDGE_WERROR "Treat warnings in navbridge code as errors" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
# libtorch (Debian libtorch-dev, CPU) for the MARVAL agent; imported here so every folder sees it.
find_package(Torch REQUIRED)

if(NAVBRIDGE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(NAVBRIDGE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "NAVBRIDGE_FUZZ needs clang (configure with -DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for navbridge's own targets only (third-party headers are included as SYSTEM).
function(navbridge_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion)
  if(NAVBRIDGE_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(NAVBRIDGE_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # GCC 12 reports false maybe-uninitialized warnings inside libstdc++ (std::regex,
    # std::function) when the sanitizers are on; they stay warnings there.
    target_compile_options(${target} PRIVATE -Wno-error=maybe-uninitialized)
  endif()
endfunction()

# navbridge_library(NAME SOURCES ... [PUBLIC ...] [PRIVATE ...]): one stage of the data flow as a
# shared library in build/lib (docs/architecture.md). Shared, so that a program loads each stage
# once and only the stages it uses, and the MARVAL library can be loaded on demand.
function(navbridge_library name)
  cmake_parse_arguments(L "" "" "SOURCES;PUBLIC;PRIVATE" ${ARGN})
  add_library(${name} SHARED ${L_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${L_PUBLIC} PRIVATE ${L_PRIVATE})
  # Calls inside a library bind to it (no PLT detour, inlining kept), as in a static build.
  target_compile_options(${name} PRIVATE -fno-semantic-interposition)
  target_link_options(${name} PRIVATE -Wl,-Bsymbolic-functions)
  if(NOT NAVBRIDGE_SANITIZE AND NOT NAVBRIDGE_FUZZ)
    # Every library names everything it uses: a missing dependency fails at link time.
    target_link_options(${name} PRIVATE -Wl,--no-undefined)
  endif()
  navbridge_warnings(${name})
endfunction()

add_subdirectory(sim)
add_subdirectory(agent)
add_subdirectory(bridge)
add_subdirectory(tools/navbridge)

if(NAVBRIDGE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
add_subdirectory(python)
if(NAVBRIDGE_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  else()
    message(STATUS "Google Benchmark not found: bench/ is not built")
  endif()
endif()
if(NAVBRIDGE_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
