# libFuzzer targets (configured only with -DSRAM_FUZZ=ON, clang). One fuzz_<name>.cpp per reader or
# parser, each defining LLVMFuzzerTestOneInput; tests/fuzz/corpus/<name>/ is its seed corpus and
# tests/fuzz/run.sh runs them all. A target links sram_fuzz_io unless fuzz_libs_<name> says otherwise.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SRAM_FUZZ needs clang: CC=clang CXX=clang++ cmake -S . -B build-fuzz -DSRAM_FUZZ=ON")
endif()

# The readers and what they call, and nothing else: simulation, control, vision and plots are not
# compiled (instrumented builds are slow on CI's two cores).
add_library(sram_fuzz_io STATIC
  ${PROJECT_SOURCE_DIR}/vision/camera_model.cpp
  ${PROJECT_SOURCE_DIR}/app/io/scenario.cpp
  ${PROJECT_SOURCE_DIR}/app/io/camera_yaml.cpp
  ${PROJECT_SOURCE_DIR}/app/io/observations_csv.cpp
  ${PROJECT_SOURCE_DIR}/app/io/dataset_reader.cpp
  ${PROJECT_SOURCE_DIR}/app/io/part_loader.cpp
  ${PROJECT_SOURCE_DIR}/app/cell/cell_config.cpp)
target_include_directories(sram_fuzz_io PUBLIC ${PROJECT_SOURCE_DIR})
# The scenario reader builds the registration configuration: the whole registration library.
target_link_libraries(sram_fuzz_io PUBLIC sram_registration Eigen3::Eigen sram_pcl yaml-cpp ${OpenCV_LIBS})

# The device codecs (Net F/T RDT and netftapi2.xml, ABB EGM with its generated protobuf code).
add_library(sram_fuzz_devices STATIC
  ${PROJECT_SOURCE_DIR}/contact/devices/netft_rdt.cpp
  ${PROJECT_SOURCE_DIR}/contact/devices/netft_xml.cpp
  ${PROJECT_SOURCE_DIR}/control/devices/egm_codec.cpp)
set(egm_gen ${CMAKE_CURRENT_BINARY_DIR}/generated/control/devices)
file(MAKE_DIRECTORY ${egm_gen})
add_custom_command(OUTPUT ${egm_gen}/egm.pb.cc ${egm_gen}/egm.pb.h
  COMMAND protobuf::protoc --cpp_out=${egm_gen} -I ${PROJECT_SOURCE_DIR}/control/devices
          ${PROJECT_SOURCE_DIR}/control/devices/egm.proto
  DEPENDS ${PROJECT_SOURCE_DIR}/control/devices/egm.proto)
target_sources(sram_fuzz_devices PRIVATE ${egm_gen}/egm.pb.cc)
target_include_directories(sram_fuzz_devices PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(sram_fuzz_devices PUBLIC Eigen3::Eigen protobuf::libprotobuf PkgConfig::LIBXML2)
foreach(name rdt egm netft_xml)
  set(fuzz_libs_${name} sram_fuzz_devices)
endforeach()

# The operator app's HTTP server (WebServer::handle_request: cpp-httplib's request parser, our
# routes and handlers) without the simulated cell: fuzz_web.cpp brings a small one.
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
find_package(SQLite3 REQUIRED)
add_library(sram_fuzz_web STATIC
  ${PROJECT_SOURCE_DIR}/app/web/web_server.cpp
  ${PROJECT_SOURCE_DIR}/app/web/auth.cpp
  ${PROJECT_SOURCE_DIR}/app/web/event_hub.cpp
  ${PROJECT_SOURCE_DIR}/app/web/store.cpp
  ${PROJECT_SOURCE_DIR}/app/web/uploads.cpp)
target_link_libraries(sram_fuzz_web PUBLIC sram_fuzz_io sram_calib Threads::Threads PkgConfig::HTTPLIB
                      PkgConfig::SODIUM SQLite::SQLite3)
set(fuzz_libs_web sram_fuzz_web)

# A new target: tests/fuzz/fuzz_<name>.cpp (+ corpus/<name>/ seeds); if it needs other code than
# sram_fuzz_io, set(fuzz_libs_<name> ...) here with a small library of just that code.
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
