# libFuzzer targets (configured only with -DSRAM_FUZZ=ON, clang). One fuzz_<name>.cpp per reader or
# parser, each defining LLVMFuzzerTestOneInput; tests/fuzz/corpus/<name>/ is its seed corpus and
# tests/fuzz/run.sh runs them all. A target links sram_fuzz_io unless fuzz_libs_<name> says otherwise.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SRAM_FUZZ needs clang: CC=clang CXX=clang++ cmake -S . -B build-fuzz -DSRAM_FUZZ=ON")
endif()

# The readers and what they call, and nothing else: the estimator, simulation and plots are not
# compiled (instrumented builds are slow on CI's two cores).
add_library(sram_fuzz_io STATIC
  ${PROJECT_SOURCE_DIR}/registration/dxf.cpp
  ${PROJECT_SOURCE_DIR}/registration/loops.cpp
  ${PROJECT_SOURCE_DIR}/registration/geometry.cpp
  ${PROJECT_SOURCE_DIR}/vision/camera_model.cpp
  ${PROJECT_SOURCE_DIR}/app/io/scenario.cpp
  ${PROJECT_SOURCE_DIR}/app/io/camera_yaml.cpp
  ${PROJECT_SOURCE_DIR}/app/io/observations_csv.cpp
  ${PROJECT_SOURCE_DIR}/app/io/dataset_reader.cpp
  ${PROJECT_SOURCE_DIR}/app/io/part_loader.cpp)
target_include_directories(sram_fuzz_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sram_fuzz_io PUBLIC Eigen3::Eigen sram_pcl yaml-cpp ${OpenCV_LIBS})

# Devices and server: add e.g. set(fuzz_libs_rdt sram_cell) when fuzz_rdt.cpp needs a library
# defined after registration/vision in the top-level CMakeLists.txt (move the SRAM_FUZZ return()
# below it).
# The device protocol decoders (ATI Net F/T RDT, ABB EGM), built from their own sources only.
add_library(sram_fuzz_rdt STATIC ${PROJECT_SOURCE_DIR}/contact/devices/netft_rdt.cpp)
target_include_directories(sram_fuzz_rdt PUBLIC ${PROJECT_SOURCE_DIR})
add_library(sram_fuzz_egm STATIC ${PROJECT_SOURCE_DIR}/control/devices/egm_codec.cpp)
protobuf_generate(TARGET sram_fuzz_egm LANGUAGE cpp
  PROTOS ${PROJECT_SOURCE_DIR}/control/devices/egm.proto
  IMPORT_DIRS ${PROJECT_SOURCE_DIR}/control/devices
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_include_directories(sram_fuzz_egm PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(sram_fuzz_egm PUBLIC Eigen3::Eigen protobuf::libprotobuf)
set_target_properties(sram_fuzz_rdt sram_fuzz_egm PROPERTIES EXCLUDE_FROM_ALL ON)
set(fuzz_libs_rdt sram_fuzz_rdt)
set(fuzz_libs_egm sram_fuzz_egm)

add_custom_target(fuzz_all)
file(GLOB fuzz_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${fuzz_srcs})
  get_filename_component(target ${src} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" name ${target})
  add_executable(${target} ${src})
  if(DEFINED fuzz_libs_${name})
    target_link_libraries(${target} PRIVATE ${fuzz_libs_${name}})
  else()
    target_link_libraries(${target} PRIVATE sram_fuzz_io)
  endif()
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_all ${target})
endforeach()

