# Host build of the firmware core: unit tests (ctest + GoogleTest), the SIL shared
# library the simulator loads, and (with clang, MT_FUZZ=ON) the command-link fuzzer.
# With the AVR toolchain file (-DCMAKE_TOOLCHAIN_FILE=firmware/cmake/avr-gcc.cmake) it
# builds the ATmega328P image instead (cmake/avr_image.cmake); targets/avr/Makefile
# builds the same image for mitotiani.firmware.build_avr().
cmake_minimum_required(VERSION 3.18)
project(mitotiani_firmware CXX)

set(CMAKE_CXX_STANDARD 14)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

if(CMAKE_SYSTEM_PROCESSOR STREQUAL "avr")
  include(cmake/avr_image.cmake)
  return()
endif()

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
option(MT_FUZZ "Build the libFuzzer command-link fuzzer (needs clang)" OFF)
option(MT_TESTS "Build the unit tests (needs GoogleTest)" ON)

add_compile_options(-Wall -Wextra -Werror -fno-exceptions -fno-rtti)

add_library(mitotiani_core INTERFACE)
target_include_directories(mitotiani_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

file(GLOB SIL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/targets/sil/*.cpp)
add_library(mitotiani_sil SHARED ${SIL_SOURCES})
target_link_libraries(mitotiani_sil PRIVATE mitotiani_core)
set_target_properties(mitotiani_sil PROPERTIES CXX_VISIBILITY_PRESET hidden)

if(MT_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  file(GLOB UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.cpp)
  foreach(src ${UNIT_TESTS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE mitotiani_core GTest::gtest_main)
    add_test(NAME ${name} COMMAND ${name})
  endforeach()
endif()

if(MT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "MT_FUZZ needs clang (configure with -DCMAKE_CXX_COMPILER=clang++-14)")
  endif()
  add_executable(command_link_fuzzer fuzz/command_link_fuzzer.cpp)
  target_link_libraries(command_link_fuzzer PRIVATE mitotiani_core)
  target_compile_options(command_link_fuzzer PRIVATE -g -O1 -fsanitize=fuzzer,address,undefined
                         -fno-sanitize-recover=undefined)
  target_link_options(command_link_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
endif()
