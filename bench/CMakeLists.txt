# Google Benchmark programs (built when Google Benchmark is found; see the top-level file).
find_package(assimp REQUIRED)

# Shared data beside the project root (the real Matterport3D graphs). Benchmarks that use it fall
# back to generated worlds when it is absent.
get_filename_component(NAVBRIDGE_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)

# navbridge_bench(NAME SOURCES... [LIBS ...])
function(navbridge_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_LIBS} benchmark::benchmark fmt::fmt Threads::Threads)
  target_compile_definitions(${name} PRIVATE NAVBRIDGE_SHARED_DIR="${NAVBRIDGE_SHARED_DIR}"
                                             NAVBRIDGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  navbridge_warnings(${name})
endfunction()

# Every bench/<name>_bench.cpp is one program, bench_<name>, linked with every navbridge library
# (bench_marval with MARVAL's too).
file(GLOB NAVBRIDGE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${NAVBRIDGE_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "_bench$" "" name ${name})
  if(name STREQUAL "marval")
    navbridge_bench(bench_${name} SOURCES ${src} LIBS navbridge_train)
  else()
    navbridge_bench(bench_${name} SOURCES ${src} LIBS navbridge_report navbridge_authoring
                                                      assimp::assimp)
  endif()
endforeach()
