# navbridge_bridge: navigation graphs, episodes, metrics, the teleport simulator, world
# generation, planning, driving, localisation. Every .cpp in this folder and its subfolders
# belongs to the library.
file(GLOB_RECURSE NAVBRIDGE_BRIDGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(navbridge_bridge ${NAVBRIDGE_BRIDGE_SOURCES})
target_include_directories(navbridge_bridge PUBLIC ${PROJECT_SOURCE_DIR})
find_package(ompl REQUIRED CONFIG PATHS /usr/share/ompl/cmake)
find_package(yaml-cpp REQUIRED)
# Maps and reports draw with OpenCV (core, imgproc, imgcodecs); tests read the PNGs back.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs dnn)
target_include_directories(navbridge_bridge SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(navbridge_bridge PUBLIC navbridge_sim navbridge_agent navbridge_marval opencv_core
                                              opencv_imgproc opencv_imgcodecs
                                       PRIVATE fmt::fmt Threads::Threads yaml-cpp ${OMPL_LIBRARIES} opencv_dnn)
navbridge_warnings(navbridge_bridge)
