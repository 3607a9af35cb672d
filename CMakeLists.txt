cmake_minimum_required(VERSION 3.18)
project(continuum_navigation)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# -Werror only where the warnings are ours to fix (scripts/run_tests turns it on); a user's
# newer compiler must not fail the build on a new warning.
option(CONTINUUM_NAVIGATION_WERROR "Treat compiler warnings as errors" OFF)
add_compile_options(-Wall -Wextra)
if(CONTINUUM_NAVIGATION_WERROR)
  add_compile_options(-Werror)
endif()
# Calls between the functions of one of our shared libraries may be inlined and bound
# directly instead of through the PLT (nobody interposes them); the results do not change.
add_compile_options(-fno-semantic-interposition)

set(ROS_COMPONENTS
  roscpp rosgraph_msgs std_msgs geometry_msgs sensor_msgs visualization_msgs diagnostic_msgs
  diagnostic_updater dynamic_reconfigure
  tf2 tf2_msgs tf2_ros tf2_eigen interactive_markers nodelet pluginlib)
find_package(catkin REQUIRED COMPONENTS ${ROS_COMPONENTS} message_generation)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fcl REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)
find_package(benchmark QUIET)

add_message_files(FILES
  TendonState.msg
  TendonVelocity.msg
  TipPositions.msg
  MovingObstacle.msg
  ObstacleArray.msg
  TargetState.msg)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES continuum_navigation_core continuum_navigation_simulation continuum_navigation_ros
  CATKIN_DEPENDS ${ROS_COMPONENTS} message_runtime
  DEPENDS EIGEN3)

# Every executable target carries the package name (target names are global in a catkin
# workspace); OUTPUT_NAME keeps the short name that rosrun and the launch files use.
function(continuum_navigation_executable name source)
  add_executable(${PROJECT_NAME}_${name} ${source})
  set_target_properties(${PROJECT_NAME}_${name} PROPERTIES OUTPUT_NAME ${name})
endfunction()

# --- Core library (src/core, include/continuum_navigation/*.hpp): kinematics, EKF and
# multi-stage EKF, collision, potential field, avoidance controller. Eigen and FCL only.
file(GLOB CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
add_library(continuum_navigation_core ${CORE_SOURCES})
add_library(continuum_navigation::core ALIAS continuum_navigation_core)
set_target_properties(continuum_navigation_core PROPERTIES EXPORT_NAME core)
target_include_directories(continuum_navigation_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(continuum_navigation_core PUBLIC Eigen3::Eigen fcl)

# --- Simulation library (src/simulation, include/continuum_navigation/simulation/): plant,
# simulated tracker, parameter files, scenarios, the trial loop and the evaluator. No ROS.
file(GLOB SIMULATION_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/simulation/*.cpp)
add_library(continuum_navigation_simulation ${SIMULATION_SOURCES})
add_library(continuum_navigation::simulation ALIAS continuum_navigation_simulation)
set_target_properties(continuum_navigation_simulation PROPERTIES EXPORT_NAME simulation)
target_link_libraries(continuum_navigation_simulation PUBLIC
  continuum_navigation_core yaml-cpp Threads::Threads)

# --- ROS glue shared by the nodes (src/ros, include/continuum_navigation/ros/): message
# conversions, parameters, the node classes.
file(GLOB ROS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/ros/*.cpp)
add_library(continuum_navigation_ros ${ROS_SOURCES})
target_include_directories(continuum_navigation_ros SYSTEM PUBLIC ${catkin_INCLUDE_DIRS})
target_link_libraries(continuum_navigation_ros PUBLIC
  continuum_navigation_simulation continuum_navigation_core ${catkin_LIBRARIES})
add_dependencies(continuum_navigation_ros ${PROJECT_NAME}_generate_messages_cpp)

# --- ROS-free command-line tools: src/tools/<name>.cpp -> executable <name>.
file(GLOB TOOL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/tools/*.cpp)
set(TOOL_TARGETS)
foreach(tool_source ${TOOL_SOURCES})
  get_filename_component(tool ${tool_source} NAME_WE)
  continuum_navigation_executable(${tool} ${tool_source})
  target_link_libraries(${PROJECT_NAME}_${tool} continuum_navigation_simulation)
  list(APPEND TOOL_TARGETS ${PROJECT_NAME}_${tool})
endforeach()

# --- ROS nodes: src/nodes/<name>.cpp -> executable <name>.
file(GLOB NODE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/nodes/*.cpp)
set(NODE_TARGETS)
foreach(node_source ${NODE_SOURCES})
  get_filename_component(node ${node_source} NAME_WE)
  continuum_navigation_executable(${node} ${node_source})
  target_link_libraries(${PROJECT_NAME}_${node} continuum_navigation_ros)
  list(APPEND NODE_TARGETS ${PROJECT_NAME}_${node})
endforeach()

# --- The three nodes as nodelets (src/nodelets), loadable into one manager: one library, the
# plugins of nodelet_plugins.xml.
add_library(continuum_navigation_nodelets src/nodelets/nodelets.cpp)
target_link_libraries(continuum_navigation_nodelets continuum_navigation_ros)
list(APPEND NODE_TARGETS continuum_navigation_nodelets)

# --- Benchmarks (Google Benchmark): bench/<name>.cpp -> executable bench_<name>. Built in the
# devel space for BENCHMARKS.md, never installed.
set(BENCH_TARGETS)
if(benchmark_FOUND)
  file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cpp)
  foreach(bench_source ${BENCH_SOURCES})
    get_filename_component(bench ${bench_source} NAME_WE)
    continuum_navigation_executable(bench_${bench} ${bench_source})
    target_link_libraries(${PROJECT_NAME}_bench_${bench} continuum_navigation_simulation
      benchmark::benchmark)
    list(APPEND BENCH_TARGETS ${PROJECT_NAME}_bench_${bench})
  endforeach()
else()
  message(STATUS "Google Benchmark not found: benchmarks are not built (apt-get install libbenchmark-dev)")
endif()

# --- Tests.
if(CATKIN_ENABLE_TESTING)
  # gtests, no ROS master needed: test/<directory>/test_<name>.cpp linked with `library`.
  function(continuum_navigation_gtests directory library)
    file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/${directory}/test_*.cpp)
    foreach(test_source ${sources})
      get_filename_component(test_name ${test_source} NAME_WE)
      catkin_add_gtest(${PROJECT_NAME}_${test_name} ${test_source}
        WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
      target_link_libraries(${PROJECT_NAME}_${test_name} ${library} gtest_main)
    endforeach()
  endfunction()
  continuum_navigation_gtests(core continuum_navigation_simulation)  # core and simulation
  continuum_navigation_gtests(ros_glue continuum_navigation_ros)  # the ROS glue's functions

  # rostests: test/ros/<name>.test.
  find_package(rostest REQUIRED)
  file(GLOB ROS_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/ros/*.test)
  foreach(test_file ${ROS_TESTS})
    add_rostest(${test_file} DEPENDENCIES ${NODE_TARGETS} ${TOOL_TARGETS})
  endforeach()

  # Two emulated machines with one master (Linux network namespaces, needs root or sudo): not a
  # rostest, since its nodes must run in namespaces that a rostest master could not reach.
  # devel/env.sh: the nodes need the package's paths even when run without a sourced workspace.
  set(multimachine_xml ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/netns-multimachine.xml)
  catkin_run_tests_target(netns multimachine netns-multimachine.xml
    COMMAND "${CATKIN_DEVEL_PREFIX}/env.sh /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/ros/multimachine.py --gtest_output=xml:${multimachine_xml}"
    DEPENDENCIES ${NODE_TARGETS} ${PROJECT_NAME}_generate_messages_py)

  # The estimator killed and respawned: rostest does not respawn nodes, so the test runs
  # roslaunch itself, with its own master.
  set(respawn_xml ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/roslaunch-respawn.xml)
  catkin_run_tests_target(roslaunch respawn roslaunch-respawn.xml
    COMMAND "${CATKIN_DEVEL_PREFIX}/env.sh /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/ros/respawn.py --gtest_output=xml:${respawn_xml}"
    DEPENDENCIES ${NODE_TARGETS} ${PROJECT_NAME}_generate_messages_py)

  # A real arm's pipeline without the arm: calibrate, then run, two launches with their own
  # masters (as on a robot), so not a rostest.
  set(hardware_xml ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/roslaunch-hardware_standin.xml)
  catkin_run_tests_target(roslaunch hardware_standin roslaunch-hardware_standin.xml
    COMMAND "${CATKIN_DEVEL_PREFIX}/env.sh /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/ros/hardware_standin.py --gtest_output=xml:${hardware_xml}"
    DEPENDENCIES ${NODE_TARGETS} ${PROJECT_NAME}_generate_messages_py)

  # The rooms: the installed core alone builds a plain CMake project (test/downstream), and each
  # library includes only what its room allows.
  set(downstream_xml ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/downstream.xml)
  catkin_run_tests_target(downstream core_alone downstream.xml
    COMMAND "/usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/downstream/check_downstream.py ${CMAKE_BINARY_DIR} --gtest_output=xml:${downstream_xml}"
    DEPENDENCIES continuum_navigation_core continuum_navigation_simulation continuum_navigation_ros
      ${NODE_TARGETS} ${TOOL_TARGETS})
endif()

# --- Install: libraries, nodes and tools, headers, launch/config/rviz, the runtime scripts.
install(TARGETS continuum_navigation_core EXPORT continuum_navigation_core_targets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(TARGETS continuum_navigation_simulation EXPORT continuum_navigation_simulation_targets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(TARGETS continuum_navigation_ros ${TOOL_TARGETS} ${NODE_TARGETS}
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY launch config rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# Scripts the launch files start; the development scripts (tables, plots, benchmarks) stay in
# the source tree.
catkin_install_python(PROGRAMS scripts/scenario_monitor.py scripts/play_bag.py scripts/tracker_standin.py
  scripts/motor_standin.py
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# CMake packages for consumers without catkin, one per library:
# find_package(continuum_navigation_core) gives continuum_navigation::core (needs Eigen and FCL
# only), find_package(continuum_navigation_simulation) continuum_navigation::simulation (adds
# yaml-cpp and threads).
include(CMakePackageConfigHelpers)
set(CN_CMAKE_DESTINATION ${CATKIN_GLOBAL_LIB_DESTINATION}/cmake)
set(CN_core_DEPENDENCIES [[
find_dependency(Eigen3 3.3 NO_MODULE)
find_dependency(fcl)]])
set(CN_simulation_DEPENDENCIES [[
find_dependency(continuum_navigation_core PATHS "${CMAKE_CURRENT_LIST_DIR}/.." NO_DEFAULT_PATH)
find_dependency(yaml-cpp)
find_dependency(Threads)]])
foreach(library core simulation)
  set(name continuum_navigation_${library})
  set(dependencies ${CN_${library}_DEPENDENCIES})
  install(EXPORT ${name}_targets NAMESPACE continuum_navigation::
    FILE ${name}Targets.cmake DESTINATION ${CN_CMAKE_DESTINATION}/${name})
  file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/export/${name}Config.cmake CONTENT
    "include(CMakeFindDependencyMacro)\n@dependencies@\ninclude(\"\${CMAKE_CURRENT_LIST_DIR}/${name}Targets.cmake\")\n"
    @ONLY)
  write_basic_package_version_file(${PROJECT_BINARY_DIR}/export/${name}ConfigVersion.cmake
    VERSION 0.1.0 COMPATIBILITY SameMinorVersion)
  install(FILES ${PROJECT_BINARY_DIR}/export/${name}Config.cmake
    ${PROJECT_BINARY_DIR}/export/${name}ConfigVersion.cmake
    DESTINATION ${CN_CMAKE_DESTINATION}/${name})
endforeach()
