find_package(GTest REQUIRED)
set(RABRL_TESTS
  feature_map_test
  map_edit_test
  map_io_test
  output_files_test
  input_limits_test
  fuzz_readers_test
  demonstration_test
  drives_test
  costmap_test
  planner_test
  motion_primitives_test
  lattice_planner_test
  movingai_test
  goal_order_test
  soft_value_iteration_test
  robot_model_test
  maxent_irl_test
  reward_space_test
  prior_test
  unseen_sum_test
  posterior_test
  rationality_test
  cli_test
  risk_test
  cost_distribution_test
  cvar_planner_test
  experiment_test
  simd_targets_test
  shards_test
)
foreach(t ${RABRL_TESTS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}.cpp)
    add_executable(${t} ${t}.cpp test_util.cpp)
    target_link_libraries(${t} PRIVATE rabrl_io Eigen3::Eigen GTest::gtest_main)
    add_dependencies(${t} rabrl_cli)
    target_compile_definitions(${t} PRIVATE
      RABRL_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
      RABRL_BINARY="$<TARGET_FILE:rabrl_cli>"
      RABRL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/.."
      RABRL_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}"
      RABRL_PYTHON="${Python3_EXECUTABLE}")
    gtest_discover_tests(${t} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endforeach()

# drives_test writes a ROS 1 bag with the rosbag API (a C++17 translation unit) when the build
# has bag support.
if(TARGET drives_test AND RABRL_HAVE_ROSBAG)
  target_sources(drives_test PRIVATE ros_bag_writer.cpp)
  set_source_files_properties(ros_bag_writer.cpp PROPERTIES COMPILE_OPTIONS "-std=c++17")
  find_path(STD_MSGS_INCLUDE_DIR std_msgs/String.h)
  target_link_libraries(drives_test PRIVATE rabrl_rosbag)
endif()

# rabrl_node against a ROS master on localhost (Debian's python3-rosmaster), when both are there.
find_program(RABRL_ROSMASTER rosmaster)
if(TARGET rabrl_node AND RABRL_ROSMASTER)
  add_executable(ros_node_test ros_node_test.cpp ros_node_helper.cpp test_util.cpp)
  set_source_files_properties(ros_node_helper.cpp PROPERTIES COMPILE_OPTIONS "-std=c++17")
  target_include_directories(ros_node_test SYSTEM PRIVATE ${ROSCPP_INCLUDE_DIR})
  target_link_libraries(ros_node_test PRIVATE rabrl_io Eigen3::Eigen GTest::gtest_main
                        ${RABRL_ROSCPP_LIBS})
  add_dependencies(ros_node_test rabrl_cli rabrl_node)
  target_compile_definitions(ros_node_test PRIVATE
    RABRL_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    RABRL_BINARY="$<TARGET_FILE:rabrl_cli>"
    RABRL_NODE="$<TARGET_FILE:rabrl_node>"
    RABRL_ROSMASTER="${RABRL_ROSMASTER}"
    RABRL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/.."
    RABRL_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
  gtest_discover_tests(ros_node_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)
endif()

# shards_test runs `mpirun -n 2|3 rabrl learn` where the build has MPI and mpirun is there.
if(TARGET shards_test AND RABRL_HAVE_MPI AND RABRL_MPIRUN)
  target_compile_definitions(shards_test PRIVATE RABRL_MPIRUN="${RABRL_MPIRUN}")
endif()
