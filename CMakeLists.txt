cmake_minimum_required(VERSION 3.16)
project(continuum_navigation)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra -Werror)

set(ROS_COMPONENTS
  roscpp rosgraph_msgs std_msgs geometry_msgs visualization_msgs diagnostic_msgs diagnostic_updater
  tf2 tf2_ros tf2_eigen interactive_markers)
find_package(catkin REQUIRED COMPONENTS ${ROS_COMPONENTS} message_generation)
find_package(Eigen3 REQUIRED)
find_package(fcl REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(benchmark QUIET)

add_message_files(FILES
  TendonState.msg
  TendonVelocity.msg
  TipPositions.msg
  MovingObstacle.msg
  ObstacleArray.msg)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES continuum_navigation_core continuum_navigation_ros
  CATKIN_DEPENDS ${ROS_COMPONENTS} message_runtime
  DEPENDS EIGEN3)

# --- Core library: kinematics, estimators, potential field, collision, plant, evaluator.
# No ROS headers here; every src/core/*.cpp belongs to it.
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
add_library(continuum_navigation_core ${CORE_SOURCES})
target_include_directories(continuum_navigation_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> ${EIGEN3_INCLUDE_DIR})
target_link_libraries(continuum_navigation_core PUBLIC fcl yaml-cpp)
find_package(Threads REQUIRED)
target_link_libraries(continuum_navigation_core PUBLIC Threads::Threads)

# --- ROS-free command-line tools: src/tools/<name>.cpp -> executable <name>.
file(GLOB TOOL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/tools/*.cpp)
set(TOOL_TARGETS)
foreach(tool_source ${TOOL_SOURCES})
  get_filename_component(tool ${tool_source} NAME_WE)
  add_executable(${tool} ${tool_source})
  target_link_libraries(${tool} continuum_navigation_core)
  list(APPEND TOOL_TARGETS ${tool})
endforeach()

# --- ROS glue shared by the nodes (message conversions, parameter loading): src/ros/*.cpp.
file(GLOB ROS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/ros/*.cpp)
if(ROS_SOURCES)
  add_library(continuum_navigation_ros ${ROS_SOURCES})
else()
  # Keep the exported library name valid before any glue exists.
  add_library(continuum_navigation_ros INTERFACE)
endif()
target_include_directories(continuum_navigation_ros SYSTEM INTERFACE ${catkin_INCLUDE_DIRS})
if(ROS_SOURCES)
  target_include_directories(continuum_navigation_ros SYSTEM PUBLIC ${catkin_INCLUDE_DIRS})
  target_link_libraries(continuum_navigation_ros PUBLIC continuum_navigation_core ${catkin_LIBRARIES})
  add_dependencies(continuum_navigation_ros ${PROJECT_NAME}_generate_messages_cpp)
endif()

# --- ROS nodes: src/nodes/<name>.cpp -> executable <name>.
file(GLOB NODE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/nodes/*.cpp)
set(NODE_TARGETS)
foreach(node_source ${NODE_SOURCES})
  get_filename_component(node ${node_source} NAME_WE)
  add_executable(${node} ${node_source})
  target_include_directories(${node} SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(${node} continuum_navigation_ros continuum_navigation_core ${catkin_LIBRARIES})
  add_dependencies(${node} ${PROJECT_NAME}_generate_messages_cpp)
  list(APPEND NODE_TARGETS ${node})
endforeach()

# --- Benchmarks (Google Benchmark): bench/<name>.cpp -> executable bench_<name>; not tests.
if(benchmark_FOUND)
  file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cpp)
  foreach(bench_source ${BENCH_SOURCES})
    get_filename_component(bench ${bench_source} NAME_WE)
    add_executable(bench_${bench} ${bench_source})
    target_link_libraries(bench_${bench} continuum_navigation_core benchmark::benchmark)
    list(APPEND TOOL_TARGETS bench_${bench})
  endforeach()
else()
  message(WARNING "Google Benchmark not found: benchmarks are not built (apt-get install libbenchmark-dev)")
endif()

# --- Tests.
if(CATKIN_ENABLE_TESTING)
  # Core gtests: test/core/test_<name>.cpp, no ROS master needed.
  file(GLOB CORE_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/core/test_*.cpp)
  foreach(test_source ${CORE_TESTS})
    get_filename_component(test_name ${test_source} NAME_WE)
    catkin_add_gtest(${test_name} ${test_source} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
    target_link_libraries(${test_name} continuum_navigation_core gtest_main)
  endforeach()

  # rostests: test/ros/<name>.test, with test/ros/<name>.cpp as its gtest node if present.
  find_package(rostest REQUIRED)
  file(GLOB ROS_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/ros/*.test)
  foreach(test_file ${ROS_TESTS})
    get_filename_component(test_name ${test_file} NAME_WE)
    if(EXISTS ${PROJECT_SOURCE_DIR}/test/ros/${test_name}.cpp)
      add_rostest_gtest(rostest_${test_name} ${test_file} test/ros/${test_name}.cpp)
      target_include_directories(rostest_${test_name} SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
      target_link_libraries(rostest_${test_name} continuum_navigation_ros continuum_navigation_core
        ${catkin_LIBRARIES})
      add_dependencies(rostest_${test_name} ${PROJECT_NAME}_generate_messages_cpp ${NODE_TARGETS})
    else()
      add_rostest(${test_file} DEPENDENCIES ${NODE_TARGETS} ${TOOL_TARGETS})
    endif()
  endforeach()

  # Two emulated machines with one master (Linux network namespaces, needs root): not a rostest,
  # since its nodes must run in namespaces that a rostest master could not reach. devel/env.sh:
  # the nodes need the package's paths even when run without a sourced workspace.
  set(multimachine_xml ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/netns-multimachine.xml)
  catkin_run_tests_target(netns multimachine netns-multimachine.xml
    COMMAND "${CATKIN_DEVEL_PREFIX}/env.sh /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/ros/multimachine.py --gtest_output=xml:${multimachine_xml}"
    DEPENDENCIES ${NODE_TARGETS} ${PROJECT_NAME}_generate_messages_py)
endif()

# --- Install.
install(TARGETS continuum_navigation_core continuum_navigation_ros ${TOOL_TARGETS} ${NODE_TARGETS}
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY launch config rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
file(GLOB PY_SCRIPTS ${PROJECT_SOURCE_DIR}/scripts/*.py)
if(PY_SCRIPTS)
  catkin_install_python(PROGRAMS ${PY_SCRIPTS} DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()
