# libFuzzer targets for the input parsers (configure with clang and -DNAVBRIDGE_FUZZ=ON; see
# scripts/fuzz). Each accepts any input: it must parse or throw InputError, nothing else.
foreach(target connectivity episodes predictions)
  add_executable(fuzz_${target} ${target}_fuzz.cpp)
  target_link_libraries(fuzz_${target} PRIVATE navbridge_graph)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  navbridge_warnings(fuzz_${target})
endforeach()
