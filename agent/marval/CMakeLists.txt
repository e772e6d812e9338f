# navbridge_marval: the MARVAL agent (libtorch model, SentencePiece tokenizer, checkpoints).
# libtorch is found in the top-level CMakeLists.txt. Only training links this library; `--agent
# marval:` loads it at run time (agent/marval_loader.h), so nothing else loads libtorch.
navbridge_library(navbridge_marval
  SOURCES checkpoint.cpp inputs.cpp library.cpp marval_agent.cpp model.cpp threads.cpp
          tokenizer.cpp
  PUBLIC navbridge_agent ${TORCH_LIBRARIES}
  PRIVATE ${CMAKE_DL_LIBS})
target_include_directories(navbridge_marval SYSTEM PUBLIC ${TORCH_INCLUDE_DIRS})

# SentencePiece behind a C interface, loaded privately at run time (tokenizer.h says why).
find_package(PkgConfig REQUIRED)
pkg_check_modules(SENTENCEPIECE REQUIRED IMPORTED_TARGET sentencepiece)
add_library(navbridge_spm MODULE spm_shim.cpp)
target_link_libraries(navbridge_spm PRIVATE PkgConfig::SENTENCEPIECE sentencepiece_train)
set_target_properties(navbridge_spm PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
add_dependencies(navbridge_marval navbridge_spm)
target_compile_definitions(navbridge_marval PRIVATE
  NAVBRIDGE_SPM_MODULE_PATH="$<TARGET_FILE:navbridge_spm>")
