cmake_minimum_required(VERSION 3.22)
project(sram_workcell VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wno-deprecated-copy -Wno-class-memaccess)
# Fuzzing (tests/fuzz/README.md): CC=clang CXX=clang++ cmake -S . -B build-fuzz -DSRAM_FUZZ=ON builds
# only the libFuzzer targets and the libraries they need, everything instrumented.
option(SRAM_FUZZ "Build only the libFuzzer targets (needs clang)" OFF)
if(SRAM_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=address,undefined)
endif()
# Sanitizer builds of the test suite (tests/sanitize.sh): address (ASan + UBSan) or thread (TSan:
# only the suites that start threads, see threads_filter_* below).
set(SRAM_SANITIZE "" CACHE STRING "Sanitizer build: address (ASan+UBSan), thread (TSan) or empty")
if(SRAM_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=address,undefined)
elseif(SRAM_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=thread)
elseif(NOT SRAM_SANITIZE STREQUAL "")
  message(FATAL_ERROR "SRAM_SANITIZE must be address, thread or empty, not '${SRAM_SANITIZE}'")
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d videoio)
# PCL's own CMake config drags in VTK (and through it MPI) for modules we do not use; the
# kd-tree, search and registration modules need only these libraries and FLANN.
find_path(PCL_INCLUDE_DIR pcl/kdtree/kdtree_flann.h PATH_SUFFIXES pcl-1.13 REQUIRED)
foreach(m common kdtree search registration features sample_consensus)
  find_library(PCL_${m}_LIBRARY pcl_${m} REQUIRED)
  list(APPEND PCL_LIBRARIES ${PCL_${m}_LIBRARY})
endforeach()
find_library(FLANN_LIBRARY flann_cpp REQUIRED)
find_library(LZ4_LIBRARY lz4 REQUIRED)
add_library(sram_pcl INTERFACE)
target_include_directories(sram_pcl SYSTEM INTERFACE ${PCL_INCLUDE_DIR})
target_link_libraries(sram_pcl INTERFACE ${PCL_LIBRARIES} ${FLANN_LIBRARY} ${LZ4_LIBRARY} Eigen3::Eigen)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 QUIET)
find_package(nlohmann_json 3 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot-c++)
# Devices: threads, protobuf (ABB EGM), cpp-httplib (Net F/T netftapi2.xml), libxml2 (its parse),
# Aravis (GenICam cameras; LGPL, linked dynamically).
find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
pkg_check_modules(LIBXML2 REQUIRED IMPORTED_TARGET libxml-2.0)
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET aravis-0.8)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)   # Debian builds it as a shared library

# One library per code folder; each globs its own sources so that files can be added freely.
function(sram_library name dir)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(srcs)
    add_library(${name} STATIC ${srcs})
    target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${name} PUBLIC Eigen3::Eigen ${ARGN})
  else()  # header-only so far
    add_library(${name} INTERFACE)
    target_include_directories(${name} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(${name} INTERFACE Eigen3::Eigen ${ARGN})
  endif()
endfunction()

sram_library(sram_registration registration)
target_link_libraries(sram_registration PRIVATE sram_pcl)
sram_library(sram_contact contact sram_registration)
find_package(Threads REQUIRED)
sram_library(sram_control control sram_registration sram_contact Threads::Threads)
sram_library(sram_calib calib ${OpenCV_LIBS})
sram_library(sram_vision vision sram_registration sram_calib ${OpenCV_LIBS})
# Device drivers and their simulated peers (contact/devices, control/devices, vision/devices).
# PRIVATE: only the driver sources need these headers, so the compile flags of everything that
# uses sram_contact / sram_control / sram_vision stay as they were (and ccache stays warm).
target_link_libraries(sram_contact PRIVATE Threads::Threads PkgConfig::LIBXML2 PkgConfig::HTTPLIB)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/generated/control/devices)
protobuf_generate(TARGET sram_control LANGUAGE cpp
  PROTOS ${CMAKE_CURRENT_SOURCE_DIR}/control/devices/egm.proto
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}/control/devices
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)  # -> generated/control/devices/egm.pb.*
target_include_directories(sram_control PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(sram_control PRIVATE Threads::Threads protobuf::libprotobuf)
target_link_libraries(sram_vision PRIVATE Threads::Threads PkgConfig::ARAVIS)

if(SRAM_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()


# The command-line program: all app/ sources but main.cpp also form a library, so that the
# end-to-end tests can drive the same code without spawning processes.
file(GLOB_RECURSE app_srcs CONFIGURE_DEPENDS app/*.cpp)
list(REMOVE_ITEM app_srcs ${CMAKE_CURRENT_SOURCE_DIR}/app/cli/main.cpp ${CMAKE_CURRENT_SOURCE_DIR}/app/cli/cmd_serve.cpp)
list(FILTER app_srcs EXCLUDE REGEX "/app/web/")
add_library(sram_app STATIC ${app_srcs})
target_include_directories(sram_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sram_app PUBLIC sram_registration sram_contact sram_control sram_vision sram_calib
  yaml-cpp nlohmann_json::nlohmann_json PkgConfig::PLPLOT ${OpenCV_LIBS} sram_pcl)
# The operator web app (app/web/ and `sram serve`) in a library of its own, with SQLite and
# libsodium. It reads its assets from app/web at run time (README, section "Operator web app").
pkg_check_modules(SODIUM REQUIRED IMPORTED_TARGET libsodium)
find_package(SQLite3 REQUIRED)
file(GLOB web_srcs CONFIGURE_DEPENDS app/web/*.cpp)
add_library(sram_web STATIC ${web_srcs} app/cli/cmd_serve.cpp)
target_link_libraries(sram_web PUBLIC sram_app Threads::Threads PRIVATE PkgConfig::HTTPLIB PkgConfig::SODIUM SQLite::SQLite3)
set_source_files_properties(app/cli/cmd_serve.cpp PROPERTIES COMPILE_DEFINITIONS SRAM_WEB_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
add_executable(sram app/cli/main.cpp)
target_link_libraries(sram PRIVATE sram_web sram_app)

enable_testing()
include(GoogleTest)
# One test executable per tests/ subfolder, linked only with what it tests, so a library's tests
# build while other folders are being worked on.
set(test_libs_registration sram_registration sram_pcl)
set(test_libs_contact sram_contact)
set(test_libs_control sram_control)
set(test_libs_calib sram_calib)
set(test_libs_vision sram_vision)
set(test_libs_app sram_app)
set(test_libs_devices sram_contact sram_control sram_vision PkgConfig::ARAVIS Threads::Threads)
# The tests that start threads, per suite (a gtest filter): the ThreadSanitizer build
# (SRAM_SANITIZE=thread) builds only these suites, and of each only the files that define such
# tests, and labels these tests `threads`
# (tests/sanitize.sh runs ctest -L threads). A new threaded suite adds its line here.
# app: Monte Carlo workers, the job runner (control loop, estimator, recorder threads), the simulated
# peers and the devices probe (EGM/RDT/HTTP peers on 127.0.0.1).
set(threads_filter_app "MonteCarlo*:JobRunner*:SimPeers*:DevicesCommand*:DeviceFactory*")
set(threads_filter_control "SpscQueue*:LatestValue*:Realtime*:Lockstep*:ControlCycle*:Histogram*:JobRuntime*")
foreach(s runtime cell devices web server)
  set(threads_filter_${s} "*")
endforeach()
# Aravis and GLib run their own threads without TSan instrumentation: the camera tests stay out.
set(threads_filter_devices "NetFt*:Egm*")
foreach(suite registration contact control calib vision app devices)
  file(GLOB_RECURSE test_srcs CONFIGURE_DEPENDS tests/${suite}/*.cpp)
  if(SRAM_SANITIZE STREQUAL "thread" AND NOT DEFINED threads_filter_${suite})
    set(test_srcs "")
  elseif(SRAM_SANITIZE STREQUAL "thread" AND NOT threads_filter_${suite} STREQUAL "*")
    # Only the files that define a test the filter selects: the TSan build then compiles 5 of the
    # 28 test files of app and control (test files are the heaviest to compile, 20-30 s of CPU
    # each under TSan), not all of them.
    string(REPLACE ":" "|" names "${threads_filter_${suite}}")
    string(REPLACE "*" "[A-Za-z0-9_]*" names "${names}")
    set(threaded_srcs "")
    foreach(f ${test_srcs})
      file(STRINGS ${f} hits REGEX "^TEST(_F|_P)?\\((${names}),")
      if(hits)
        list(APPEND threaded_srcs ${f})
      endif()
    endforeach()
    set(test_srcs ${threaded_srcs})
  endif()
  if(test_srcs)
    add_executable(test_${suite} ${test_srcs})
    target_link_libraries(test_${suite} PRIVATE ${test_libs_${suite}} GTest::gtest_main)
    target_compile_definitions(test_${suite} PRIVATE
      SRAM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
      SRAM_SHARED_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../shared"
      SRAM_BINARY="$<TARGET_FILE:sram>")
    if(suite STREQUAL "app")
      add_dependencies(test_${suite} sram)
    endif()
    if(SRAM_SANITIZE STREQUAL "thread")
      gtest_discover_tests(test_${suite} TEST_FILTER "${threads_filter_${suite}}" DISCOVERY_TIMEOUT 120
                           PROPERTIES TIMEOUT 1800 LABELS threads)
    elseif(SRAM_SANITIZE STREQUAL "address")  # label suite_<name>: tests/sanitize.sh SRAM_ASAN_SUITES
      gtest_discover_tests(test_${suite} DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 1800 LABELS suite_${suite})
    else()
      gtest_discover_tests(test_${suite} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
    endif()
  endif()
endforeach()

# The operator web app: HTTP-level tests (real server on 127.0.0.1, port 0) and a real-browser test
# (Debian chromium headless + chromium-driver + python3-selenium) driving a whole job.
file(GLOB web_test_srcs CONFIGURE_DEPENDS tests/web/*.cpp)
if(web_test_srcs)
  add_executable(test_web ${web_test_srcs})
  target_link_libraries(test_web PRIVATE sram_web PkgConfig::HTTPLIB GTest::gtest_main)
  target_compile_definitions(test_web PRIVATE SRAM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                             SRAM_SHARED_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../shared")
  if(SRAM_SANITIZE STREQUAL "thread")  # server threads: part of the TSan stage (not the browser test)
    gtest_discover_tests(test_web DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 1800 LABELS threads)
  elseif(SRAM_SANITIZE STREQUAL "address")
    gtest_discover_tests(test_web DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 1800 LABELS "threads;suite_web")
  else()
    gtest_discover_tests(test_web DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS threads)
  endif()
  add_test(NAME web_browser COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/web/browser_test.py
           --sram $<TARGET_FILE:sram> --source ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(web_browser PROPERTIES TIMEOUT 300)
  # The same in a browser with `sram serve data/cells/sim.yaml --sim`: the job over EGM + Net F/T.
  add_test(NAME web_browser_protocols COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/web/browser_test.py
           --sram $<TARGET_FILE:sram> --source ${CMAKE_CURRENT_SOURCE_DIR} --cell ${CMAKE_CURRENT_SOURCE_DIR}/data/cells/sim.yaml)
  set_tests_properties(web_browser_protocols PROPERTIES TIMEOUT 300)
endif()

file(GLOB bench_srcs CONFIGURE_DEPENDS tests/bench/*.cpp)
if(bench_srcs AND SRAM_SANITIZE STREQUAL "")
  add_executable(sram_bench ${bench_srcs})
  target_link_libraries(sram_bench PRIVATE sram_app benchmark::benchmark benchmark::benchmark_main)
  target_compile_definitions(sram_bench PRIVATE SRAM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                             SRAM_SHARED_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../shared")
endif()
