# The navbridge program (main.cpp) only dispatches: each sub-command is its own program,
# libexec/navbridge/navbridge-NAME, linked with the libraries that command uses and no others.

# Option parsing and error handling that every command program shares.
add_library(navbridge_tool STATIC output_file.cpp run_command.cpp world_source.cpp)
target_link_libraries(navbridge_tool PUBLIC navbridge_core CLI11::CLI11 fmt::fmt)
navbridge_warnings(navbridge_tool)

add_executable(navbridge main.cpp)
target_include_directories(navbridge PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(navbridge PRIVATE CLI11::CLI11)
navbridge_warnings(navbridge)

# MPI (`--mpi`, eval and robustness): AUTO (default) builds it when OpenMPI is installed; ON
# requires it; OFF not.
set(NAVBRIDGE_WITH_MPI AUTO CACHE STRING "Build --mpi support (OpenMPI): AUTO, ON or OFF")
find_package(MPI COMPONENTS CXX QUIET)
if(NAVBRIDGE_WITH_MPI STREQUAL "AUTO")
  set(navbridge_mpi ${MPI_CXX_FOUND})
else()
  set(navbridge_mpi ${NAVBRIDGE_WITH_MPI})
endif()
if(navbridge_mpi AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "NAVBRIDGE_WITH_MPI is ON but no MPI was found (apt-get install libopenmpi-dev)")
endif()

# The commands that run episodes (eval, merge, validate, robustness) share their set-up.
add_library(navbridge_tool_run STATIC cmd_eval.cpp cmd_validate.cpp eval_setup.cpp
                                      mpi_session.cpp)
target_link_libraries(navbridge_tool_run PUBLIC navbridge_tool navbridge_run)
navbridge_warnings(navbridge_tool_run)
if(navbridge_mpi)
  target_link_libraries(navbridge_tool_run PRIVATE MPI::MPI_CXX)
  target_compile_definitions(navbridge_tool_run PRIVATE NAVBRIDGE_WITH_MPI=1)
  message(STATUS "navbridge: --mpi support with ${MPI_CXX_LIBRARY_VERSION_STRING}")
  set(NAVBRIDGE_HAVE_MPI ON PARENT_SCOPE)
  set(NAVBRIDGE_MPIEXEC ${MPIEXEC_EXECUTABLE} PARENT_SCOPE)
else()
  set(NAVBRIDGE_HAVE_MPI OFF PARENT_SCOPE)
endif()

# navbridge_command(NAME ADD_FUNCTION SOURCES... LIBS ...)
set(NAVBRIDGE_COMMAND_TARGETS "")
function(navbridge_command name add)
  cmake_parse_arguments(C "" "" "SOURCES;LIBS" ${ARGN})
  set(target navbridge-${name})
  add_executable(${target} command_main.cpp ${C_SOURCES})
  target_compile_definitions(${target} PRIVATE NAVBRIDGE_COMMAND_NAME="${name}"
                                               NAVBRIDGE_COMMAND_ADD=${add})
  target_link_libraries(${target} PRIVATE navbridge_tool ${C_LIBS})
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                                             ${CMAKE_BINARY_DIR}/libexec/navbridge)
  navbridge_warnings(${target})
  set(NAVBRIDGE_COMMAND_TARGETS ${NAVBRIDGE_COMMAND_TARGETS} ${target} PARENT_SCOPE)
endfunction()

navbridge_command(score addScore SOURCES cmd_score.cpp LIBS navbridge_graph)
navbridge_command(graph-stats addGraphStats SOURCES cmd_graph_stats.cpp LIBS navbridge_world)
navbridge_command(build-graph addBuildGraph SOURCES cmd_build_graph.cpp LIBS navbridge_authoring navbridge_report)
navbridge_command(graph-fit addGraphFit SOURCES cmd_graph_fit.cpp LIBS navbridge_authoring)
navbridge_command(worldgen addWorldgen SOURCES cmd_worldgen.cpp LIBS navbridge_authoring)
navbridge_command(sample addSample SOURCES cmd_sample.cpp LIBS navbridge_authoring)
navbridge_command(eval addEval LIBS navbridge_tool_run)
navbridge_command(merge addMerge LIBS navbridge_tool_run)
navbridge_command(validate addValidate LIBS navbridge_tool_run)
navbridge_command(convert addConvert SOURCES cmd_convert.cpp LIBS navbridge_run)
navbridge_command(export-submission addExportSubmission SOURCES cmd_export_submission.cpp
                  LIBS navbridge_run)
# robustness also writes its plots and report (navbridge_report).
navbridge_command(robustness addRobustness SOURCES cmd_robustness.cpp
                  LIBS navbridge_tool_run navbridge_report)
navbridge_command(map addMap SOURCES cmd_map.cpp LIBS navbridge_report)
navbridge_command(report addReport SOURCES cmd_report.cpp LIBS navbridge_report)
navbridge_command(train addTrain SOURCES cmd_train.cpp LIBS navbridge_train)
navbridge_command(render addRender SOURCES cmd_render.cpp LIBS navbridge_world navbridge_render)
navbridge_command(features addFeatures SOURCES cmd_features.cpp LIBS navbridge_features)

# `navbridge` and every command program: what the end-to-end tests run.
add_custom_target(navbridge_programs ALL DEPENDS navbridge ${NAVBRIDGE_COMMAND_TARGETS})
