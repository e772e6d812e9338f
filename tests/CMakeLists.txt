find_package(GTest REQUIRED)
include(GoogleTest)

# Shared test data beside the project root (real Matterport3D graphs, third-party scenes).
# Tests that need it skip with a message when it is absent.
get_filename_component(NAVBRIDGE_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)

add_library(navbridge_test_common INTERFACE)
target_include_directories(navbridge_test_common INTERFACE ${PROJECT_SOURCE_DIR})
target_compile_definitions(navbridge_test_common INTERFACE
  NAVBRIDGE_SHARED_DIR="${NAVBRIDGE_SHARED_DIR}"
  NAVBRIDGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  NAVBRIDGE_BINARY_DIR="${PROJECT_BINARY_DIR}"
  # mpiexec when navbridge was built with --mpi support, else empty (the MPI tests skip).
  NAVBRIDGE_MPIEXEC="$<$<BOOL:${NAVBRIDGE_HAVE_MPI}>:${NAVBRIDGE_MPIEXEC}>")
target_link_libraries(navbridge_test_common INTERFACE GTest::gtest GTest::gtest_main fmt::fmt
                                                     Threads::Threads)

# Every tests/<path>/<name>_test.cpp is one GoogleTest program, <path>_<name>_test with the
# slashes as underscores; the tree mirrors the libraries' (tests/bridge/motion/planner_test.cpp
# tests bridge/motion/planner.cpp). Each links every library but MARVAL's, which only its own
# tests and the training tests load. They all depend on the navbridge programs, which the
# end-to-end tests run.
find_package(ZLIB REQUIRED)
find_package(assimp REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
file(GLOB_RECURSE NAVBRIDGE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src ${NAVBRIDGE_TEST_SOURCES})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${src})
  # The sanitizer build runs the unit label only (scripts/test --asan): it does not build the
  # end-to-end programs of tests/cli.
  if(NAVBRIDGE_SANITIZE AND rel MATCHES "^cli/")
    continue()
  endif()
  string(REGEX REPLACE "\\.cpp$" "" target ${rel})
  string(REPLACE "/" "_" target ${target})
  add_executable(${target} ${src})
  target_link_libraries(${target} PRIVATE navbridge_test_common navbridge_report navbridge_authoring
                                          navbridge_features ZLIB::ZLIB assimp::assimp opencv_core
                                          opencv_imgcodecs)
  target_include_directories(${target} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
  # tests/agent/marval_loader_test.cpp is not one of them: it checks that the loader brings the
  # library in. The feature export test compares the export with MARVAL's training views.
  if(rel MATCHES "^agent/marval/|^bridge/train/|^bridge/features/feature_export_test|configs_test")
    target_link_libraries(${target} PRIVATE navbridge_train)
  endif()
  navbridge_warnings(${target})
  add_dependencies(${target} navbridge_programs)
  # End-to-end tests of the program (tests/cli) are labelled e2e; the sanitizer build runs the
  # unit label only.
  if(rel MATCHES "^cli/")
    set(label e2e)
  else()
    set(label unit)
  endif()
  gtest_discover_tests(${target} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label})
endforeach()

# navbridge score against the independent Python reference of the spec: on the real graphs when
# ../shared/data is present, and always on the bundled demo graph.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME reference_score_demo
  COMMAND ${PROJECT_SOURCE_DIR}/tests/reference/check_score.sh $<TARGET_FILE:navbridge>
          ${PROJECT_SOURCE_DIR}/worlds/demo_scoring/connectivity
          ${CMAKE_CURRENT_BINARY_DIR}/reference_demo 300 11)
add_test(NAME reference_score_mp3d
  COMMAND ${PROJECT_SOURCE_DIR}/tests/reference/check_score.sh $<TARGET_FILE:navbridge>
          ${NAVBRIDGE_SHARED_DIR}/data/mp3d-connectivity
          ${CMAKE_CURRENT_BINARY_DIR}/reference_mp3d 1500 5)
set_tests_properties(reference_score_mp3d PROPERTIES SKIP_RETURN_CODE 77 LABELS "e2e")
set_tests_properties(reference_score_demo PROPERTIES LABELS "e2e")
