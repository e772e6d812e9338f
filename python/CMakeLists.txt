# The Python modules (pybind11): `navbridge` (worlds, robots, the bridge step by step, eval,
# results) and `MatterSim` (MatterSim's batched API over bridge::GraphSim, plus embodiment).
# Both are written to build/python/: PYTHONPATH=build/python python3 -c "import MatterSim".
# See docs/python.md.

if(NAVBRIDGE_SANITIZE OR NAVBRIDGE_FUZZ)
  message(STATUS "python/: not built in sanitizer or fuzz builds")
  return()
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
# pybind11's FindPython mode, on the interpreter found above.
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND OR NOT Python3_Development.Module_FOUND)
  message(STATUS "pybind11 or the Python headers not found: the Python modules are not built")
  return()
endif()

set(NAVBRIDGE_PYTHON_DIR ${CMAKE_BINARY_DIR}/python)

# Shared code of both modules: InputError as ValueError.
add_library(navbridge_pycommon STATIC common.cpp)
target_link_libraries(navbridge_pycommon PUBLIC navbridge_core pybind11::headers Python3::Module)
set_target_properties(navbridge_pycommon PROPERTIES POSITION_INDEPENDENT_CODE ON)
navbridge_warnings(navbridge_pycommon)

# The worlds both modules share, and MatterSim's bodies and camera images (python/embodiment.h):
# a library of its own, which the MatterSim module loads only when it needs a body, a world
# folder or an image.
navbridge_library(navbridge_python_embodiment
  SOURCES embodiment.cpp scene_images.cpp worlds.cpp
  PUBLIC navbridge_run)

pybind11_add_module(navbridge_python MODULE navbridge_module.cpp)
set_target_properties(navbridge_python PROPERTIES OUTPUT_NAME navbridge
                      LIBRARY_OUTPUT_DIRECTORY ${NAVBRIDGE_PYTHON_DIR})
target_link_libraries(navbridge_python PRIVATE navbridge_pycommon navbridge_python_embodiment)
navbridge_warnings(navbridge_python)

# MatterSim links the graph library only (teleport on Matterport3D graphs).
pybind11_add_module(mattersim_python MODULE mattersim_module.cpp embodiment_loader.cpp)
set_target_properties(mattersim_python PROPERTIES OUTPUT_NAME MatterSim
                      LIBRARY_OUTPUT_DIRECTORY ${NAVBRIDGE_PYTHON_DIR})
target_link_libraries(mattersim_python PRIVATE navbridge_pycommon navbridge_graph)
add_dependencies(mattersim_python navbridge_python_embodiment)
navbridge_warnings(mattersim_python)

# The modules are part of the default build: `ninja -C build` (and so scripts/test) builds them.
add_custom_target(navbridge_python_modules ALL DEPENDS navbridge_python mattersim_python)

if(NAVBRIDGE_BUILD_TESTS)
  # Replays a recorded action trace through the C++ GraphSim and prints the states, so the Python
  # tests compare MatterSim's states against C++ without going through the bindings.
  add_executable(graph_sim_replay ${PROJECT_SOURCE_DIR}/tests/python/graph_sim_replay.cpp)
  target_link_libraries(graph_sim_replay PRIVATE navbridge_world fmt::fmt)
  navbridge_warnings(graph_sim_replay)

  get_filename_component(NAVBRIDGE_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" ABSOLUTE)
  # Every tests/python/test_*.py is one ctest test, python_<name>; e2e tests are named *_e2e.py.
  file(GLOB NAVBRIDGE_PY_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tests/python/test_*.py)
  foreach(src ${NAVBRIDGE_PY_TESTS})
    get_filename_component(name ${src} NAME_WE)
    if(name MATCHES "_e2e$")
      set(label e2e)
    else()
      set(label unit)
    endif()
    add_test(NAME python_${name} COMMAND ${Python3_EXECUTABLE} ${src})
    set_tests_properties(python_${name} PROPERTIES
      LABELS ${label} SKIP_RETURN_CODE 77
      ENVIRONMENT "PYTHONPATH=${NAVBRIDGE_PYTHON_DIR};NAVBRIDGE_SOURCE_DIR=${PROJECT_SOURCE_DIR};NAVBRIDGE_SHARED_DIR=${NAVBRIDGE_SHARED_DIR};NAVBRIDGE_BINARY_DIR=${CMAKE_BINARY_DIR}")
  endforeach()
endif()
