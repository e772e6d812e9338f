# navbridge_agent: the agent API and the agents. Every .cpp in this folder belongs to it.
file(GLOB NAVBRIDGE_AGENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(navbridge_agent ${NAVBRIDGE_AGENT_SOURCES})
target_include_directories(navbridge_agent PUBLIC ${PROJECT_SOURCE_DIR})
navbridge_warnings(navbridge_agent)
# nlohmann::json for the external-agent protocol (header-only).
target_link_libraries(navbridge_agent PUBLIC nlohmann_json::nlohmann_json)
add_subdirectory(marval)
