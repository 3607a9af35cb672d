# A downstream project that uses only the ROS-free core library of an installed
# continuum_navigation: no catkin, no roscpp. test/downstream/check_downstream.py configures,
# builds and runs it against an install prefix.
cmake_minimum_required(VERSION 3.16)
project(continuum_navigation_downstream CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(continuum_navigation_core REQUIRED)

add_executable(one_ekf_step one_ekf_step.cpp)
target_link_libraries(one_ekf_step PRIVATE continuum_navigation::core)
