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
find_package(Catch2 2 REQUIRED)
find_package(muparser REQUIRED)  # spec constraints
# OpenCV DNN (libopencv-dnn-dev) ships no CMake config without the full libopencv-dev.
find_path(OPENCV_INCLUDE_DIR opencv2/dnn.hpp PATH_SUFFIXES opencv4 REQUIRED)
find_library(OPENCV_DNN_LIB opencv_dnn REQUIRED)
find_library(OPENCV_CORE_LIB opencv_core REQUIRED)


option(RRCF_SANITIZE "build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RRCF_FUZZ "build the libFuzzer targets only (clang)" OFF)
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

add_subdirectory(src)

add_executable(rrcf
  apps/rrcf/main.cpp
  apps/rrcf/commands.cpp
  apps/rrcf/flags.cpp
  apps/rrcf/cmd_explain.cpp
  apps/rrcf/cmd_batch.cpp
  apps/rrcf/cmd_check.cpp
  apps/rrcf/cmd_render.cpp
  apps/rrcf/cmd_verify.cpp
  apps/rrcf/cmd_diff.cpp
  apps/rrcf/cmd_merge.cpp)
target_link_libraries(rrcf PRIVATE rrcf_lib CLI11::CLI11 spdlog::spdlog)

if(RRCF_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

enable_testing()
add_subdirectory(tests)
add_subdirectory(bench)
