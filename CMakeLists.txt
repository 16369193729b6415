cmake_minimum_required(VERSION 3.22)
project(rrcf VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Every dependency is a Debian package (scripts/install-deps.sh); nothing is fetched.
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(TBB REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(Catch2 2 REQUIRED)
find_package(muparser REQUIRED)  # spec constraints
find_package(PkgConfig REQUIRED)
pkg_check_modules(RSVG REQUIRED IMPORTED_TARGET librsvg-2.0 cairo)  # PNG pictures
# OpenCV DNN (libopencv-dnn-dev) ships no CMake config without the full libopencv-dev.
find_path(OPENCV_INCLUDE_DIR opencv2/dnn.hpp PATH_SUFFIXES opencv4 REQUIRED)
find_library(OPENCV_DNN_LIB opencv_dnn REQUIRED)
find_library(OPENCV_CORE_LIB opencv_core REQUIRED)


option(RRCF_SANITIZE "build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RRCF_FUZZ "build the libFuzzer targets only (clang)" OFF)
option(RRCF_COVERAGE "build with gcov instrumentation (make coverage)" OFF)
if(RRCF_COVERAGE)
  add_compile_options(--coverage -O0)
  add_link_options(--coverage)
endif()
if(RRCF_SANITIZE OR RRCF_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(RRCF_FUZZ)
  # The libFuzzer convention: lets readers skip checksums the fuzzer cannot forge.
  add_compile_options(-fsanitize=fuzzer-no-link -DFUZZING_BUILD_MODE_UNSAFE_FOR_PRODUCTION)
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports false -Wrestrict positives inside std::string (GCC bug 105329).
  add_compile_options(-Wno-restrict)
endif()

# The backends are shared modules, which take the layers' code in (src/CMakeLists.txt).
# No symbol of ours is ever interposed: inlining stays as in a PIE build.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-fno-semantic-interposition)
add_subdirectory(src)

# The binary; bench/ builds the same sources with the backends linked in, to time a start beside it.
set(RRCF_APP_SOURCES
  apps/rrcf/main.cpp
  apps/rrcf/commands.cpp
  apps/rrcf/flags.cpp
  apps/rrcf/progress.cpp
  apps/rrcf/cmd_explain.cpp
  apps/rrcf/cmd_batch.cpp
  apps/rrcf/cmd_check.cpp
  apps/rrcf/cmd_render.cpp
  apps/rrcf/cmd_verify.cpp
  apps/rrcf/cmd_diff.cpp
  apps/rrcf/cmd_merge.cpp
  apps/rrcf/cmd_status.cpp
  apps/rrcf/cmd_atlas.cpp
  apps/rrcf/cmd_compare.cpp)
# The Python package (pip install ./python, through scikit-build-core): every
# layer and both backends linked into one module, with the CLI's flag checks.
if(SKBUILD)
  find_package(Python 3.9 COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(nanobind CONFIG REQUIRED)
  nanobind_add_module(_rrcf python/src/rrcf_python.cpp apps/rrcf/flags.cpp)
  target_link_libraries(_rrcf PRIVATE rrcf_lib CLI11::CLI11 spdlog::spdlog fmt::fmt)
  install(TARGETS _rrcf LIBRARY DESTINATION rrcf)
  return()
endif()

add_executable(rrcf ${RRCF_APP_SOURCES})
target_link_libraries(rrcf PRIVATE rrcf_layers rrcf_backend_loaders CLI11::CLI11 spdlog::spdlog fmt::fmt)
add_dependencies(rrcf rrcf-onnx rrcf-png)  # loaded from lib/rrcf/ beside it

if(RRCF_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

# Installed like a Unix tool: the binary, a man page and a bash completion (both
# written from the binary's own --help, so they follow its flags), and the
# example specs and policies (small files: under 1 MB in all).
include(GNUInstallDirs)
find_program(HELP2MAN help2man)
if(NOT HELP2MAN)
  message(FATAL_ERROR "help2man not found: it writes the man page rrcf.1 from rrcf --help "
    "(Debian package help2man: apt-get install help2man, or scripts/install-deps.sh)")
endif()
set(completion ${CMAKE_CURRENT_BINARY_DIR}/rrcf.bash-completion)
set(man_commands ${CMAKE_CURRENT_BINARY_DIR}/rrcf-commands.h2m)
# The binary runs at build time: no leak report from a sanitizer build may fail it.
set(run_rrcf ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0)
add_custom_command(OUTPUT ${completion} ${man_commands}
  COMMAND ${run_rrcf} ${CMAKE_COMMAND} -DRRCF=$<TARGET_FILE:rrcf>
    -DTEMPLATE=${PROJECT_SOURCE_DIR}/scripts/rrcf.bash-completion.in -DCOMPLETION=${completion}
    -DMAN_INCLUDE=${man_commands} -P ${PROJECT_SOURCE_DIR}/scripts/help-files.cmake
  DEPENDS rrcf scripts/help-files.cmake scripts/rrcf.bash-completion.in
  COMMENT "Writing the bash completion and the man page's command list from rrcf --help")
# help2man runs `rrcf` found on PATH, so the page says rrcf, not the build path.
add_custom_command(OUTPUT rrcf.1
  COMMAND ${run_rrcf} "PATH=$<TARGET_FILE_DIR:rrcf>:$ENV{PATH}" ${HELP2MAN} --no-info --section=1
    --include=${PROJECT_SOURCE_DIR}/docs/rrcf.h2m --include=${man_commands} --output=rrcf.1 rrcf
  DEPENDS rrcf docs/rrcf.h2m ${man_commands}
  COMMENT "Writing the man page rrcf.1 with help2man")
add_custom_target(rrcf_docs ALL DEPENDS rrcf.1 ${completion})

install(TARGETS rrcf RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# Not CMAKE_INSTALL_LIBDIR (multiarch on Debian): the binary looks in ../lib/rrcf from its own directory.
install(TARGETS rrcf-onnx rrcf-png LIBRARY DESTINATION ${CMAKE_INSTALL_BINDIR}/../lib/rrcf)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rrcf.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES ${completion} DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions RENAME rrcf)
install(DIRECTORY configs policies DESTINATION ${CMAKE_INSTALL_DATADIR}/rrcf)
# The bring-your-own-model paths need no checkout: the examples, the policy-program helper
# (PYTHONPATH=PREFIX/share/rrcf/python) and the SB3 converter as a command of its own.
install(DIRECTORY examples DESTINATION ${CMAKE_INSTALL_DATADIR}/rrcf PATTERN __pycache__ EXCLUDE)
install(FILES python/rrcf_policy.py DESTINATION ${CMAKE_INSTALL_DATADIR}/rrcf/python)
install(PROGRAMS tools/sb3_to_onnx.py DESTINATION ${CMAKE_INSTALL_BINDIR} RENAME rrcf-sb3-to-onnx)

enable_testing()
add_subdirectory(tests)
add_subdirectory(bench)
