# Benchmark helpers (make bench); not part of the tested product.
add_executable(rrcf_bench_inference inference_only.cpp)
target_include_directories(rrcf_bench_inference SYSTEM PRIVATE ${OPENCV_INCLUDE_DIR})
target_link_libraries(rrcf_bench_inference PRIVATE ${OPENCV_DNN_LIB} ${OPENCV_CORE_LIB})

add_executable(rrcf_bench_protocol process_protocol.cpp)
target_link_libraries(rrcf_bench_protocol PRIVATE rrcf_lib)

# The binary as it was before its backends became modules: OpenCV and librsvg
# linked in (bench/start.py times a start of each).
list(TRANSFORM RRCF_APP_SOURCES PREPEND ${PROJECT_SOURCE_DIR}/ OUTPUT_VARIABLE linked_sources)
add_executable(rrcf_bench_linked EXCLUDE_FROM_ALL ${linked_sources})  # make bench builds it
target_link_libraries(rrcf_bench_linked PRIVATE rrcf_lib CLI11::CLI11 spdlog::spdlog fmt::fmt)

# The network runtimes alone, OpenCV DNN and the native evaluator (bench/backends.py).
add_executable(rrcf_bench_backends backends.cpp)
target_include_directories(rrcf_bench_backends PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(rrcf_bench_backends PRIVATE rrcf_lib)
