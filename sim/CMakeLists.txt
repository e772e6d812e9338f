# navbridge_sim: scenes, robot bodies, physics (Bullet), collision (FCL), noise, rendering.
# Every .cpp in this folder belongs to the library.
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(assimp REQUIRED)
find_package(yaml-cpp REQUIRED)
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
pkg_check_modules(FCL REQUIRED IMPORTED_TARGET fcl)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

file(GLOB NAVBRIDGE_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(navbridge_sim ${NAVBRIDGE_SIM_SOURCES})
target_include_directories(navbridge_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(navbridge_sim
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE ZLIB::ZLIB fmt::fmt assimp::assimp yaml-cpp PkgConfig::BULLET PkgConfig::FCL
          PkgConfig::OSMESA opencv_core opencv_imgproc opencv_imgcodecs Threads::Threads)
target_include_directories(navbridge_sim SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
navbridge_warnings(navbridge_sim)
