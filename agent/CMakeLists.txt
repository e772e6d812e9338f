# navbridge_agent: the agent API (observation, action) and the agents that need no model:
# oracle, random, replay, the DAgger expert, external programs over JSON lines, and the loader
# that brings in the MARVAL library (agent/marval/) only when a `marval:` agent is asked for.
navbridge_library(navbridge_agent
  SOURCES dagger_expert.cpp external_agent.cpp lowlevel_oracle.cpp marval_loader.cpp oracle_agent.cpp
          replay_agent.cpp
  PUBLIC navbridge_core nlohmann_json::nlohmann_json)
add_subdirectory(marval)
