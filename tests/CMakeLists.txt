include(Catch)

# The fuzz targets' corpus and every crash input, replayed by plain builds of the targets.
set(fuzz_targets spec state policy_csv policy_yaml policy_json policy_npy seeds checkpoint onnx_info batch_files report
  process_protocol)
set(fuzz_sources)
foreach(target ${fuzz_targets})
  list(APPEND fuzz_sources fuzz/fuzz_${target}.cpp)
  set_source_files_properties(fuzz/fuzz_${target}.cpp PROPERTIES COMPILE_DEFINITIONS LLVMFuzzerTestOneInput=fuzz_${target})
endforeach()
add_executable(rrcf_fuzz_replay fuzz/replay.cpp ${fuzz_sources})
target_link_libraries(rrcf_fuzz_replay PRIVATE rrcf_lib)
target_include_directories(rrcf_fuzz_replay PRIVATE ${PROJECT_SOURCE_DIR}/src)  # the private readers it fuzzes
add_test(NAME fuzz_corpus_replay COMMAND rrcf_fuzz_replay ${CMAKE_CURRENT_SOURCE_DIR}/fuzz)
# Debian's python3 (with python3-torch, -onnx, -numpy), not the first python3 on PATH (a pyenv
# one has none of them); -DPython3_EXECUTABLE=... picks another deliberately (a venv's).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter)
message(STATUS "tests run with ${Python3_EXECUTABLE}")

add_executable(rrcf_tests
  unit/main.cpp
  unit/test_space.cpp
  unit/test_spec.cpp
  unit/test_state.cpp
  unit/test_policy_file.cpp
  unit/test_search.cpp
  unit/test_crosscheck.cpp
  unit/test_onnx.cpp
  unit/test_constraints.cpp
  unit/test_report_verify.cpp
  unit/test_pictures.cpp
  unit/test_atlas.cpp
  unit/test_fill.cpp
  unit/test_box_search.cpp
  unit/test_inputs.cpp
  unit/test_native.cpp
)
target_link_libraries(rrcf_tests PRIVATE rrcf_lib Catch2::Catch2)
target_include_directories(rrcf_tests PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(rrcf_tests PRIVATE RRCF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# --warn NoTests: an entry whose name filter matches no test case fails instead of
# passing empty (a ';' in a name splits it as a CMake list: two such cases never ran).
catch_discover_tests(rrcf_tests EXTRA_ARGS --warn NoTests)

# End-to-end tests of the real binary.
add_test(NAME cli_end_to_end
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_cli.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR})

# Checks that need what a machine may lack (../shared, Chromium): each its own
# entry, reported as skipped (exit 77) when it cannot run; in CI (CI=true) a
# missing prerequisite fails instead.
foreach(check
    "cli_reference_map:test_cli.py:reference_map_through_the_cli"
    "cli_reference_networks:test_cli.py:reference_networks_match_their_maps"
    "cli_chromium_screenshot:test_render.py:chromium_screenshot_is_not_blank"
    "cli_first_hour_screenshot:test_first_hour.py:chromium_screenshot_of_the_first_hour_page"
    "cli_atlas_reference_networks:test_atlas.py:reference_network_atlases_equal_their_maps"
    "cli_compare_thesis_tables:test_compare.py:the_thesis_tables_from_the_reference_networks"
    "cli_policy_pytorch_cnn:test_policies.py:a_pytorch_cnn_program_explains_as_its_table"
    "cli_sb3_reference_models:test_policies.py:sb3_models_convert_to_their_reference_maps"
    "cli_sb3_converter:test_policies.py:sb3_actor_critic_and_refusals"
    "cli_sb3_converter_spec:test_policies.py:sb3_converter_keeps_a_specs_observation_block"
    "cli_decision_margins:test_policies.py:margins_are_the_networks_outputs_as_torch_computes_them"
    "cli_min_margin:test_policies.py:min_margin_regions_hold_only_clear_winners"
    "cli_sb3_converter_hostile:test_policies.py:sb3_converter_refuses_hostile_files_and_links"
    "cli_policy_recipes:test_policies.py:the_recipes_in_docs_policies_run"
    "cli_gymnasium_taxi:test_gymnasium.py:taxi_state_index_actions_and_map_are_gymnasiums"
    "cli_gymnasium_taxi_optimal:test_gymnasium.py:the_shipped_optimal_taxi_table_is_optimal_under_gymnasiums_dynamics"
    "cli_gymnasium_spec:test_gymnasium.py:a_spec_from_gymnasiums_taxi_gives_the_shipped_reports_byte_for_byte"
    "cli_gymnasium_grid_worlds:test_gymnasium.py:frozenlake_and_cliffwalking_from_gymnasium_explained_as_the_definitions_say"
    "cli_minigrid_observation:test_gymnasium.py:minigrid_full_observations_are_indexed_x_then_y"
    "cli_sb3_real_environments:test_gymnasium.py:sb3_models_of_real_environments_convert_to_what_sb3_predicts"
    "cli_minigrid_egocentric_view:test_gymnasium.py:the_example_cnns_view_is_minigrids_own"
    "cli_thesis_minigrid_imitation:test_gymnasium.py:the_imitation_of_the_thesis_code_reproduces_tables_8_4_to_8_6"
    "cli_thesis_minigrid_sb3_predict:test_gymnasium.py:the_thesis_model_run_by_sb3_itself_answers_as_its_converted_network"
    "cli_thesis_minigrid_model:test_gymnasium.py:the_thesis_minigrid_model_is_fed_the_observation_minigrid_and_the_thesis_wrapper_make"
    "cli_backends_reference:test_backends.py:the_thesis_reference_networks_run_alike_on_both_runtimes")
  string(REPLACE ":" ";" parts "${check}")
  list(GET parts 0 name)
  list(GET parts 1 script)
  list(GET parts 2 function)
  add_test(NAME ${name} COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/${script}
    $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR} --only=${function})
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77)
endforeach()

# The Python package, built by pip into a fresh venv (minutes the first time: the core compiles again).
add_test(NAME python_package COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_python.py
  $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR} --only=the_python_package_installs_and_answers_as_the_cli)
set_tests_properties(python_package PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 1800)

add_executable(rrcf_conformance conformance/main.cpp conformance/test_reference_regions.cpp
  conformance/test_reference_networks.cpp)
target_link_libraries(rrcf_conformance PRIVATE rrcf_lib Catch2::Catch2 yaml-cpp)
target_compile_definitions(rrcf_conformance PRIVATE
  RRCF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RRCF_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
add_test(NAME conformance_taxi_reference COMMAND rrcf_conformance)
set_tests_properties(conformance_taxi_reference PROPERTIES SKIP_RETURN_CODE 77)

add_test(NAME cli_batch_merge_diff
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_batch.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR})

add_test(NAME cli_policies
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_policies.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR})

add_test(NAME cli_backends
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_backends.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_backends PROPERTIES SKIP_RETURN_CODE 77)
add_test(NAME cli_bounds
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_bounds.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_bounds PROPERTIES SKIP_RETURN_CODE 77)
add_test(NAME cli_render
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_render.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR})

# rrcf atlas against one explain per state, its files, its bad cases.
add_test(NAME cli_atlas
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_atlas.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR})

# rrcf compare: per seed as explain, --all as the atlases, --render, bad setups.
add_test(NAME cli_compare
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_compare.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR})

# A newcomer's path: a new spec and policy, explain, batch --seeds all, SVG/HTML/PNG pictures measured for overlaps.
add_test(NAME cli_first_hour
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_first_hour.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR})

add_test(NAME cli_bad_inputs
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_bad_inputs.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR})

add_test(NAME cli_limits_interrupts
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_limits.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli_limits_interrupts PROPERTIES RUN_SERIAL TRUE)
add_test(NAME cli_constraints_targets
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_constraints.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR})
add_test(NAME cli_verify
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_verify.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR})

# The layers' includes point one way (docs/design.md).
add_test(NAME layering COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/layering.py ${PROJECT_SOURCE_DIR})

# `cmake --install` into a scratch prefix: the binary and examples, the man page, the bash completion.
add_test(NAME cli_install
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_install.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR}
    ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR})

# examples/ci-regression/check.sh's UPDATE=1 and the freshness of its golden directory.
add_test(NAME cli_ci_regression_update
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_ci_regression.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR})

# Every mutant of tools/mutate.py still applies exactly once (make mutate cannot rot).
add_test(NAME mutants_apply COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/mutants_apply.py ${PROJECT_SOURCE_DIR})

# Hostile inputs beyond the case files: planted links in a resumed batch, endless stdin, failing renames
# (the LD_PRELOAD shim below), a program's processes after rrcf is SIGKILLed, terminal escapes.
add_library(rrcf_fault_shim MODULE fault/fault_shim.cpp)
target_link_libraries(rrcf_fault_shim PRIVATE ${CMAKE_DL_LIBS})
set_target_properties(rrcf_fault_shim PROPERTIES PREFIX "")
add_test(NAME cli_hostile
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_hostile.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR}
    $<TARGET_FILE:rrcf_fault_shim>)

# examples/slurm/ on a real single-node Slurm (tests/slurm/cluster.sh): 500 seeds in 4 tasks, a scancel and its
# rerun, a stepped array; skipped without slurm-wlm, failing in CI.
add_test(NAME cli_slurm_real
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_slurm_real.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR}
  --only=the_shipped_workflow_on_a_real_slurm)
set_tests_properties(cli_slurm_real PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900)
# examples/slurm/ (the sbatch template and submit.sh) under a stand-in sbatch: merged equals one batch, reruns.
add_test(NAME cli_slurm_workflow
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e/test_slurm.py $<TARGET_FILE:rrcf> ${PROJECT_SOURCE_DIR})
