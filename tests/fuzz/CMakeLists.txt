# libFuzzer targets for sepmon's parsers (issue 9). A project of its own, so that the normal gcc
# build is untouched:   CC=clang CXX=clang++ cmake -S tests/fuzz -B build-fuzz
# (`make fuzz` does this and runs every target; docs/safety.md "Fuzzing").
# Every sepmon source is compiled with coverage instrumentation and ASan + UBSan; the targets
# link libFuzzer's main.
cmake_minimum_required(VERSION 3.22)
project(sepmon_fuzz C CXX)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): CC=clang CXX=clang++")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(sanitizers "-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined")
set(CMAKE_C_FLAGS "${CMAKE_C_FLAGS} ${sanitizers} -fno-omit-frame-pointer")
set(CMAKE_CXX_FLAGS "${CMAKE_CXX_FLAGS} ${sanitizers} -fno-omit-frame-pointer")
set(SEPMON_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(SEPMON_BUILD_BENCH OFF CACHE BOOL "" FORCE)
get_filename_component(sepmon_root ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
add_subdirectory(${sepmon_root} sepmon EXCLUDE_FROM_ALL)
# Imported targets of the project's find_package calls are not visible up here.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core)

add_custom_target(fuzz_targets)
# sepmon_add_fuzzer(NAME SOURCES... LIBS ...): fuzz_NAME, seeds in corpus/NAME.
function(sepmon_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(fuzz_${name} ${ARG_SOURCES})
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_LIBS})
  target_include_directories(fuzz_${name} PRIVATE ${sepmon_root}/include ${sepmon_root}/src)
  target_compile_options(fuzz_${name} PRIVATE -Wall -Wextra)
  target_compile_definitions(fuzz_${name} PRIVATE SEPMON_FUZZ_SOURCE_DIR="${sepmon_root}")
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  add_dependencies(fuzz_targets fuzz_${name})
endfunction()

# The text parsers with just what they need (instead of all of sepmon_core and
# sepmon_perception, which take most of an instrumented build): their own sources, the geometry
# library for the pose-model names and the body dimensions.
add_library(sepmon_fuzz_parsers STATIC
  ${sepmon_root}/perception/openpose_reader.cpp
  ${sepmon_root}/src/io/rig.cpp ${sepmon_root}/src/io/yaml_fields.cpp
  ${sepmon_root}/src/io/text_format.cpp ${sepmon_root}/src/io/joint_states.cpp
  ${sepmon_root}/src/sim/scenario.cpp ${sepmon_root}/src/sim/human_motion.cpp
  ${sepmon_root}/src/sim/human_model.cpp)
target_link_libraries(sepmon_fuzz_parsers PUBLIC sepmon::geometry opencv_core yaml-cpp
  nlohmann_json::nlohmann_json)
target_include_directories(sepmon_fuzz_parsers PUBLIC ${sepmon_root}/include)
sepmon_add_fuzzer(openpose SOURCES openpose_fuzzer.cpp LIBS sepmon_fuzz_parsers)
sepmon_add_fuzzer(rig SOURCES rig_fuzzer.cpp LIBS sepmon_fuzz_parsers)
sepmon_add_fuzzer(scenario SOURCES scenario_fuzzer.cpp LIBS sepmon_fuzz_parsers)
sepmon_add_fuzzer(joint_states SOURCES joint_states_fuzzer.cpp LIBS sepmon_fuzz_parsers)
# The PCD reader alone (its own parser; PCL only writes, and reads as a test reference):
# instrumenting all of sepmon_perception takes too long.
find_package(PCL REQUIRED COMPONENTS common io filters)
add_library(sepmon_fuzz_pcd STATIC ${sepmon_root}/perception/pcd_reader.cpp
  ${sepmon_root}/perception/pcd_layout.cpp
  ${sepmon_root}/perception/cloud_fusion.cpp ${sepmon_root}/perception/depth_to_cloud.cpp
  ${sepmon_root}/perception/crop_voxel.cpp ${sepmon_root}/perception/pixel_projection.cpp)
target_link_libraries(sepmon_fuzz_pcd PUBLIC ${PCL_LIBRARIES} opencv_core TBB::tbb)
target_include_directories(sepmon_fuzz_pcd PUBLIC ${sepmon_root}/include ${PCL_INCLUDE_DIRS})
target_compile_definitions(sepmon_fuzz_pcd PUBLIC ${PCL_DEFINITIONS})
sepmon_add_fuzzer(pcd SOURCES pcd_fuzzer.cpp LIBS sepmon_fuzz_pcd)
sepmon_add_fuzzer(expression_model SOURCES expression_model_fuzzer.cpp LIBS sepmon::uncertainty)
# The model-file reader lives in the `propagate` subcommand: the target runs that subcommand.
sepmon_add_fuzzer(propagate_model
  SOURCES propagate_model_fuzzer.cpp ${sepmon_root}/apps/cmd_propagate.cpp
  LIBS sepmon::uncertainty CLI11::CLI11 nlohmann_json::nlohmann_json yaml-cpp)
target_include_directories(fuzz_propagate_model PRIVATE ${sepmon_root}/apps)
