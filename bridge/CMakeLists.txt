# The bridge's libraries, one per stage of the data flow (docs/architecture.md). Each links only
# the stages below it; the graph stage needs nothing but navbridge_core, so the scorer, GraphSim
# and the teleport MatterSim module load no physics, planner, renderer or libtorch.
find_package(ompl REQUIRED CONFIG PATHS /usr/share/ompl/cmake)
find_package(yaml-cpp REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs dnn)
find_package(ZLIB REQUIRED)

# Graphs, episodes (R2R, RxR and VLN-CE files: zlib writes .json.gz), the teleport simulator,
# graph statistics; metrics and scoring.
navbridge_library(navbridge_graph
  SOURCES graph/episodes.cpp graph/graph_sim.cpp graph/graph_stats.cpp graph/nav_graph.cpp
          graph/vlnce_episodes.cpp metrics/continuous.cpp metrics/metrics.cpp metrics/scoring.cpp
  PUBLIC navbridge_core Eigen3::Eigen
  PRIVATE fmt::fmt ZLIB::ZLIB)

# World folders: world.yaml, the scene mesh, the graph, objects and episode sets.
navbridge_library(navbridge_world
  SOURCES world/world.cpp
  PUBLIC navbridge_graph navbridge_sim
  PRIVATE fmt::fmt yaml-cpp)

# Planning (OMPL), control, localisation and noise for a body on a graph.
navbridge_library(navbridge_motion
  SOURCES motion/controller.cpp motion/localiser.cpp motion/noise.cpp motion/outcome.cpp
          motion/planner.cpp
  PUBLIC navbridge_graph navbridge_sim
  PRIVATE fmt::fmt ${OMPL_LIBRARIES})
target_include_directories(navbridge_motion SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})

# One episode: the runner, the observations it gives agents, the step-wise session.
navbridge_library(navbridge_episode
  SOURCES episode/observations.cpp episode/record.cpp episode/runner.cpp episode/runner_moves.cpp episode/runner_moves_space.cpp
          episode/session.cpp
  PUBLIC navbridge_motion navbridge_render navbridge_agent
  PRIVATE fmt::fmt Threads::Threads opencv_core opencv_imgproc opencv_dnn)

# World generation and graph building for any mesh.
navbridge_library(navbridge_authoring
  SOURCES authoring/graph_build.cpp authoring/graph_build_edges.cpp authoring/graph_build_grid.cpp
          authoring/graph_fit.cpp authoring/worldgen/catalogue.cpp
          authoring/worldgen/episode_sampler.cpp authoring/worldgen/floor_plan.cpp
          authoring/worldgen/furnisher.cpp authoring/worldgen/geometry.cpp
          authoring/worldgen/graph_builder.cpp authoring/worldgen/house.cpp
          authoring/worldgen/instruction_writer.cpp authoring/worldgen/mesher.cpp
          authoring/worldgen/obstacles.cpp authoring/worldgen/scene_world.cpp
          authoring/worldgen/worldgen.cpp
  PUBLIC navbridge_world navbridge_motion
  PRIVATE fmt::fmt Threads::Threads)

# Many episodes: evaluation, shards, validation, conversion to VLN-CE episodes, robustness sweeps,
# agents by name.
navbridge_library(navbridge_run
  SOURCES run/agent_factory.cpp run/bootstrap.cpp run/comparison.cpp run/eval_setup.cpp
          run/evaluation.cpp run/robustness.cpp
          run/robustness_sweep.cpp run/run_folder.cpp run/run_inputs.cpp run/shard.cpp
          run/submission.cpp run/summary.cpp run/validate_run.cpp run/validation.cpp
          run/validation_output.cpp run/vlnce_convert.cpp
  PUBLIC navbridge_episode navbridge_world
  PRIVATE navbridge_features fmt::fmt Threads::Threads opencv_core opencv_imgproc
          opencv_imgcodecs)

# Maps and HTML reports of runs.
navbridge_library(navbridge_report
  SOURCES report/map.cpp report/map_draw.cpp report/plot.cpp report/report.cpp
          report/robustness_report.cpp
  PUBLIC navbridge_run
  PRIVATE fmt::fmt opencv_core opencv_imgproc opencv_imgcodecs)

# MARVAL training: generated worlds, roll-outs, DAgger (the model itself is agent/marval/).
navbridge_library(navbridge_train
  SOURCES train/marval_train.cpp train/marval_train_config.cpp train/marval_train_data.cpp
  PUBLIC navbridge_run navbridge_authoring navbridge_marval
  PRIVATE fmt::fmt yaml-cpp Threads::Threads)

# Feature export: every node's 36-view features in the TSV layout (EnvDrop, Recurrent-VLN-BERT)
# and, with Debian's HDF5 (libhdf5-dev), the HDF5 layout (HAMT, DUET). Without HDF5 the TSV
# layout still builds and --format hdf5 is an error that says so.
# FindHDF5 compiles a C test program to find the library; navbridge compiles no C itself.
enable_language(C)
find_package(HDF5 COMPONENTS C)
navbridge_library(navbridge_features
  SOURCES features/feature_export.cpp features/feature_file.cpp
  PUBLIC navbridge_episode navbridge_world
  PRIVATE fmt::fmt Threads::Threads)
if(HDF5_FOUND)
  target_include_directories(navbridge_features SYSTEM PRIVATE ${HDF5_INCLUDE_DIRS})
  target_link_libraries(navbridge_features PRIVATE ${HDF5_C_LIBRARIES})
  target_compile_definitions(navbridge_features PRIVATE NAVBRIDGE_WITH_HDF5=1 ${HDF5_DEFINITIONS})
  message(STATUS "navbridge: HDF5 feature files with HDF5 ${HDF5_VERSION}")
else()
  target_compile_definitions(navbridge_features PRIVATE NAVBRIDGE_WITH_HDF5=0)
  message(STATUS "navbridge: HDF5 not found: features --format hdf5 is not built")
endif()
