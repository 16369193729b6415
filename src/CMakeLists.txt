# One library per layer; each links only the layers below it and the packages
# it needs, so the dependencies point one way:
#
#   core ── util ── spec ── policy (+ policy/onnx) ── report ── render ── batch
#                                                          └── verify
#
# core (the search) links oneTBB and nothing else: an include of a file,
# YAML or ONNX header there fails to link, and tests/layering.py fails.
#
# The two backends that need heavy libraries, ONNX (OpenCV DNN) and PNG
# (librsvg), are reached through a table of functions (policy/onnx_backend.hpp,
# render/png_backend.hpp): the tests link them (rrcf_lib), while the binary
# loads them as the modules lib/rrcf/rrcf-onnx.so and rrcf-png.so on first use
# (rrcf_layers and rrcf_backend_loaders), so that a start costs no OpenCV (util/plugin.hpp).

add_library(rrcf_core
  core/space.cpp
  core/box.cpp
  core/box_search.cpp
  core/atlas.cpp
  core/slab_plan.cpp
  core/search.cpp
  core/certify.cpp
  core/region_fill.cpp
  core/metric_walk.cpp)
target_link_libraries(rrcf_core PUBLIC TBB::tbb)

# The build's identity, which the binary and its modules compare (util/plugin.hpp).
file(GLOB_RECURSE project_headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/*.hpp ${PROJECT_SOURCE_DIR}/src/*.hpp)
set(build_id ${PROJECT_BINARY_DIR}/generated/util/build_id.hpp)
set(build_settings "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} ${CMAKE_BUILD_TYPE} ${CMAKE_CXX_FLAGS}")
string(APPEND build_settings " sanitize=${RRCF_SANITIZE} fuzz=${RRCF_FUZZ}")
add_custom_command(OUTPUT ${build_id}
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} "-DSETTINGS=${build_settings}" -DOUT=${build_id}
    -P ${PROJECT_SOURCE_DIR}/scripts/build-id.cmake
  DEPENDS ${project_headers} ${PROJECT_SOURCE_DIR}/scripts/build-id.cmake
  COMMENT "Hashing the headers into the build's identity")
add_custom_target(rrcf_build_id DEPENDS ${build_id})

add_library(rrcf_util
  util/error.cpp
  util/files.cpp
  util/output.cpp
  util/csv.cpp
  util/spelling.cpp
  util/child_process.cpp
  util/utf8.cpp
  util/json_input.cpp
  util/plugin.cpp)
target_link_libraries(rrcf_util PRIVATE OpenSSL::Crypto ${CMAKE_DL_LIBS})
target_include_directories(rrcf_util PUBLIC ${PROJECT_BINARY_DIR}/generated)
add_dependencies(rrcf_util rrcf_build_id)

add_library(rrcf_spec
  spec/spec.cpp
  spec/state.cpp
  spec/validity.cpp
  spec/observation.cpp
  spec/observation_yaml.cpp
  spec/render_layout.cpp
  spec/yaml_util.cpp)
target_link_libraries(rrcf_spec PUBLIC rrcf_core rrcf_util yaml-cpp PRIVATE muparser::muparser TBB::tbb)

add_library(rrcf_policy_onnx
  policy/onnx/onnx_model.cpp
  policy/onnx/dense_network.cpp
  policy/onnx/onnx_policy.cpp
  policy/onnx/native_backend.cpp
  policy/onnx/network_bounds.cpp
  policy/onnx/opencv_backend.cpp
  policy/onnx/onnx_backend.cpp)
target_include_directories(rrcf_policy_onnx SYSTEM PRIVATE ${OPENCV_INCLUDE_DIR})
target_link_libraries(rrcf_policy_onnx PUBLIC rrcf_spec PRIVATE ${OPENCV_DNN_LIB} ${OPENCV_CORE_LIB})

add_library(rrcf_policy
  policy/formats.cpp
  policy/policy_file.cpp
  policy/table.cpp
  policy/csv_policy.cpp
  policy/index_map_policy.cpp
  policy/npy_policy.cpp
  policy/cached_policy.cpp
  policy/decision_margin.cpp
  policy/clear_winner.cpp
  policy/process_policy.cpp
  policy/process_protocol.cpp
  policy/check.cpp)
target_link_libraries(rrcf_policy PUBLIC rrcf_spec PRIVATE nlohmann_json::nlohmann_json)

add_library(rrcf_report
  report/report.cpp
  report/listing.cpp
  report/json_text.cpp
  report/json_report.cpp
  report/csv_report.cpp
  report/text_report.cpp
  report/region_mask.cpp
  report/atlas_files.cpp
  report/atlas_shard.cpp
  report/comparison.cpp
  report/json_field.cpp
  report/report_reader.cpp)
target_link_libraries(rrcf_report PUBLIC rrcf_policy PRIVATE nlohmann_json::nlohmann_json)

add_library(rrcf_render
  render/picture.cpp
  render/panel_svg.cpp
  render/text_metrics.cpp
  render/render_svg.cpp
  render/render_html.cpp
  render/render_comparison.cpp
  render/render_png.cpp
  render/render_atlas.cpp)
target_link_libraries(rrcf_render PUBLIC rrcf_report PRIVATE nlohmann_json::nlohmann_json)

add_library(rrcf_render_png render/png/rsvg_png.cpp)
target_link_libraries(rrcf_render_png PUBLIC rrcf_util PRIVATE PkgConfig::RSVG)

add_library(rrcf_batch
  batch/batch.cpp
  batch/batch_files.cpp
  batch/merge.cpp
  batch/atlas_merge.cpp
  batch/batch_status.cpp
  batch/diff.cpp
  batch/seeds.cpp
  batch/checkpoint.cpp)
target_link_libraries(rrcf_batch PUBLIC rrcf_render PRIVATE nlohmann_json::nlohmann_json spdlog::spdlog TBB::tbb)

add_library(rrcf_verify
  verify/verify.cpp)
target_link_libraries(rrcf_verify PUBLIC rrcf_report)

# The backends loaded: the binary's alternatives to rrcf_policy_onnx and
# rrcf_render_png. Objects, not an archive, so that they are linked wherever
# the layers that call them stand on the link line.
add_library(rrcf_backend_loaders OBJECT policy/onnx_module.cpp render/png_module.cpp)
target_link_libraries(rrcf_backend_loaders PUBLIC rrcf_util)

# A module: a backend with what it uses of the layers below, which
# --exclude-libs keeps to itself; only its entry (in `entry`) is exported.
function(rrcf_module name backend entry)
  add_library(${name} MODULE ${entry})
  target_link_libraries(${name} PRIVATE ${backend})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_options(${name} PRIVATE -Wl,--exclude-libs,ALL)
  if(NOT RRCF_SANITIZE AND NOT RRCF_FUZZ)  # the sanitizers' runtimes are the binary's
    target_link_options(${name} PRIVATE -Wl,--no-undefined)
  endif()
  # $<0:> keeps multi-config generators from adding a directory per configuration.
  set_target_properties(${name} PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/rrcf$<0:>)
endfunction()
rrcf_module(rrcf-onnx rrcf_policy_onnx policy/onnx/module.cpp)
rrcf_module(rrcf-png rrcf_render_png render/png/module.cpp)

foreach(layer core util spec policy_onnx policy report render render_png batch verify backend_loaders)
  target_include_directories(rrcf_${layer} PUBLIC ${PROJECT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endforeach()

# Every layer, without a backend: with the loaders, the binary.
add_library(rrcf_layers INTERFACE)
target_link_libraries(rrcf_layers INTERFACE rrcf_verify rrcf_batch rrcf_render rrcf_report rrcf_policy rrcf_spec rrcf_core
  rrcf_util)
# Everything linked, for the tests, the fuzz targets and the benchmarks.
add_library(rrcf_lib INTERFACE)
target_link_libraries(rrcf_lib INTERFACE rrcf_layers rrcf_policy_onnx rrcf_render_png)
