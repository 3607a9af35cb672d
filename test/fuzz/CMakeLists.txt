# The message-handling fuzz target, built apart from catkin with clang and libFuzzer so that
# every source it runs is instrumented: scripts/run_fuzz configures it into .catkin_ws/fuzz/.
# CN_MESSAGE_INCLUDE_DIR: the package's generated message headers (catkin's devel/include).
cmake_minimum_required(VERSION 3.18)
project(continuum_navigation_fuzz CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "libFuzzer needs clang (CMAKE_CXX_COMPILER=clang++)")
endif()
if(NOT EXISTS "${CN_MESSAGE_INCLUDE_DIR}/continuum_navigation/TipPositions.h")
  message(FATAL_ERROR "no generated messages in CN_MESSAGE_INCLUDE_DIR='${CN_MESSAGE_INCLUDE_DIR}'")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fcl REQUIRED)
# Debian's ROS libraries: the serialisation overrun error and ros::Time's normalisation.
find_library(ROSCPP_SERIALIZATION roscpp_serialization REQUIRED)
find_library(ROSTIME rostime REQUIRED)
find_library(CPP_COMMON cpp_common REQUIRED)

get_filename_component(REPO "${CMAKE_CURRENT_LIST_DIR}/../.." ABSOLUTE)
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${REPO}/src/core/*.cpp)
set(SOURCES
  fuzz_message_handling.cpp seed_corpus.cpp ${CORE_SOURCES} ${REPO}/src/ros/conversions.cpp)
add_executable(fuzz_message_handling ${SOURCES})
set(IGNORELIST ${CMAKE_CURRENT_LIST_DIR}/coverage_ignorelist.txt)
set_property(SOURCE ${SOURCES} APPEND PROPERTY OBJECT_DEPENDS ${IGNORELIST})
# Asserts stay on (no NDEBUG): an Eigen index out of range aborts like any other finding.
set(SANITIZERS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined)
target_compile_options(fuzz_message_handling PRIVATE
  ${SANITIZERS} -fsanitize-coverage-ignorelist=${IGNORELIST}
  -O1 -g -fno-omit-frame-pointer -Wall -Wextra)
target_link_options(fuzz_message_handling PRIVATE ${SANITIZERS})
target_include_directories(fuzz_message_handling PRIVATE ${REPO}/include)
target_include_directories(fuzz_message_handling SYSTEM PRIVATE ${CN_MESSAGE_INCLUDE_DIR})
target_link_libraries(fuzz_message_handling PRIVATE
  Eigen3::Eigen fcl ${ROSCPP_SERIALIZATION} ${ROSTIME} ${CPP_COMMON})
