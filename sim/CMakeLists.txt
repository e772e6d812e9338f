# The simulator's libraries, from the bottom of the data flow up (docs/architecture.md):
#
#   navbridge_core    sim/core/    errors, angles, strict JSON/YAML input, random numbers, seeds,
#                                  progress, loading libraries on demand; nothing of ours below it
#   navbridge_sim     sim/         scenes (assimp), robot bodies, FCL collision, Bullet physics,
#                                  mesh export
#   navbridge_render  sim/render/  the OSMesa renderer (cameras, panoramas, image output)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(assimp REQUIRED)
find_package(yaml-cpp REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
pkg_check_modules(FCL REQUIRED IMPORTED_TARGET fcl)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(meshoptimizer REQUIRED)

navbridge_library(navbridge_core
  SOURCES core/base64.cpp core/error.cpp core/json_input.cpp core/library.cpp core/progress.cpp core/rng.cpp
          core/yaml_config.cpp
  PUBLIC nlohmann_json::nlohmann_json yaml-cpp
  PRIVATE fmt::fmt ZLIB::ZLIB ${CMAKE_DL_LIBS})

navbridge_library(navbridge_sim
  SOURCES body_spec.cpp collision.cpp mesh_export.cpp physics.cpp scene.cpp
  PUBLIC navbridge_core Eigen3::Eigen
  PRIVATE fmt::fmt assimp::assimp yaml-cpp PkgConfig::BULLET PkgConfig::FCL Threads::Threads)

navbridge_library(navbridge_render
  SOURCES render/contact_sheet.cpp render/render.cpp render/render_config.cpp
          render/render_cubemap.cpp render/render_upload.cpp
  PUBLIC navbridge_sim
  PRIVATE fmt::fmt yaml-cpp PkgConfig::OSMESA opencv_core opencv_imgproc opencv_imgcodecs
          meshoptimizer::meshoptimizer)
target_include_directories(navbridge_render SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
