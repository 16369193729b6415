# libFuzzer targets (make fuzz; clang only): each loader on arbitrary bytes.
foreach(target spec state policy_csv policy_yaml policy_json policy_npy seeds checkpoint onnx_info batch_files report process_protocol)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE rrcf_lib)
  target_include_directories(fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
