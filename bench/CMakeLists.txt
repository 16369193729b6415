# Benchmark helpers (make bench); not part of the tested product.
add_executable(rrcf_bench_inference inference_only.cpp)
target_include_directories(rrcf_bench_inference SYSTEM PRIVATE ${OPENCV_INCLUDE_DIR})
target_link_libraries(rrcf_bench_inference PRIVATE ${OPENCV_DNN_LIB} ${OPENCV_CORE_LIB})

add_executable(rrcf_bench_protocol process_protocol.cpp)
target_link_libraries(rrcf_bench_protocol PRIVATE rrcf_lib)
