# navbridge_marval: the MARVAL agent (libtorch model, SentencePiece tokenizer, checkpoints).
# libtorch is found in the top-level CMakeLists.txt.
add_library(navbridge_marval checkpoint.cpp inputs.cpp marval_agent.cpp model.cpp threads.cpp
                            tokenizer.cpp)
target_include_directories(navbridge_marval PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(navbridge_marval SYSTEM PUBLIC ${TORCH_INCLUDE_DIRS})
target_link_libraries(navbridge_marval PUBLIC navbridge_agent navbridge_sim ${TORCH_LIBRARIES}
                                       PRIVATE ${CMAKE_DL_LIBS})
navbridge_warnings(navbridge_marval)

# SentencePiece behind a C interface, loaded privately at run time (tokenizer.h says why).
find_package(PkgConfig REQUIRED)
pkg_check_modules(SENTENCEPIECE REQUIRED IMPORTED_TARGET sentencepiece)
add_library(navbridge_spm MODULE spm_shim.cpp)
target_link_libraries(navbridge_spm PRIVATE PkgConfig::SENTENCEPIECE sentencepiece_train)
set_target_properties(navbridge_spm PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
add_dependencies(navbridge_marval navbridge_spm)
target_compile_definitions(navbridge_marval PRIVATE
  NAVBRIDGE_SPM_MODULE_PATH="$<TARGET_FILE:navbridge_spm>")
