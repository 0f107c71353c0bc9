cmake_minimum_required(VERSION 3.25)
project(rabrl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(RABRL_WERROR "Treat warnings as errors" OFF)
option(RABRL_BUILD_TESTS "Build the tests" ON)
option(RABRL_BUILD_BENCH "Build the benchmarks" ON)
option(RABRL_BUILD_PYTHON "Build the Python package (needs pybind11-dev and python3-dev)" ON)

add_compile_options(-Wall -Wextra -Wpedantic)
# No implicit fused multiply-adds: the lane-batched solver is bit for bit equal to single solves
# only if every lane rounds like the scalar code, on any CPU and with any -march.
add_compile_options(-ffp-contract=off)
if(RABRL_WERROR)
  add_compile_options(-Werror)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(hwy REQUIRED)
find_package(OpenMP REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
find_package(Python3 REQUIRED COMPONENTS Interpreter)

# Core: maps, robot model, posterior, planner. No file I/O, prints nothing.
add_library(rabrl
  src/feature_map.cpp
  src/map_edit.cpp
  src/demonstration.cpp
  src/drives.cpp
  src/costmap.cpp
  src/planner.cpp
  src/motion_primitives.cpp
  src/dubins.cpp
  src/reeds_shepp.cpp
  src/lattice_planner.cpp
  src/motion_graph.cpp
  src/vector_math.cpp
  src/sweep_kernel.cpp
  src/goal_order.cpp
  src/soft_value_iteration.cpp
  src/fork_join.cpp
  src/robot_model.cpp
  src/batch_evaluator.cpp
  src/maxent_irl.cpp
  src/reward_space.cpp
  src/unseen_sum.cpp
  src/prior.cpp
  src/rationality.cpp
  src/posterior.cpp
  src/risk.cpp
  src/cost_distribution.cpp
  src/cvar_planner.cpp
  src/statistics.cpp
  src/village.cpp
  src/experiment.cpp
)
target_include_directories(rabrl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rabrl PUBLIC OpenMP::OpenMP_CXX PRIVATE Boost::boost)
# Highway: on x86 its headers only, with the two dispatch functions in src/simd_targets.cpp
# (libhwy.so costs every process ~2.5 ms at load); elsewhere libhwy.so.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(rabrl PRIVATE src/simd_targets.cpp)
  target_include_directories(rabrl SYSTEM PRIVATE
                             $<TARGET_PROPERTY:hwy::hwy,INTERFACE_INCLUDE_DIRECTORIES>)
else()
  target_link_libraries(rabrl PRIVATE hwy::hwy)
endif()

# Adapters: file formats.
add_library(rabrl_io
  src/io/image_io.cpp
  src/io/map_io.cpp
  src/io/demonstration_io.cpp
  src/io/costmap_io.cpp
  src/io/model_io.cpp
  src/io/primitives_io.cpp
  src/io/drives_io.cpp
  src/io/batch_io.cpp
  src/io/bag_io.cpp
  src/io/text.cpp
  src/io/module_loader.cpp
  src/io/output_files.cpp
  src/io/stb_impl.cpp
)
target_include_directories(rabrl_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# ROS 1 bags, optional (docs/ros.md): Debian's librosbag-storage-dev, libnav-msgs-dev,
# libgeometry-msgs-dev and pluginlib-dev. Without them the project builds and `rabrl demos --bag`
# says what to install.
find_path(ROSBAG_INCLUDE_DIR rosbag/bag.h)
find_path(NAV_MSGS_INCLUDE_DIR nav_msgs/Odometry.h)
find_path(GEOMETRY_MSGS_INCLUDE_DIR geometry_msgs/PoseWithCovarianceStamped.h)
set(RABRL_ROSBAG_INCLUDES)
foreach(h pluginlib/class_loader.hpp class_loader/class_loader.hpp rcutils/types.h
          rcpputils/filesystem_helper.hpp ament_index_cpp/get_package_prefix.hpp)
  string(REGEX REPLACE "/.*" "" pkg ${h})
  find_path(RABRL_INC_${pkg} ${h} PATH_SUFFIXES ${pkg})
  list(APPEND RABRL_ROSBAG_INCLUDES ${RABRL_INC_${pkg}})
endforeach()
set(RABRL_ROSBAG_LIBS)
foreach(l rosbag_storage roscpp_serialization rostime cpp_common console_bridge boost_filesystem)
  find_library(RABRL_LIB_${l} ${l})
  list(APPEND RABRL_ROSBAG_LIBS ${RABRL_LIB_${l}})
endforeach()
option(RABRL_WITH_ROSBAG "Read ROS 1 bags when the Debian packages are there" ON)
set(RABRL_HAVE_ROSBAG ${RABRL_WITH_ROSBAG})
set(rabrl_rosbag_parts ${ROSBAG_INCLUDE_DIR} ${NAV_MSGS_INCLUDE_DIR} ${GEOMETRY_MSGS_INCLUDE_DIR}
    ${RABRL_ROSBAG_INCLUDES} ${RABRL_ROSBAG_LIBS})
foreach(v IN LISTS rabrl_rosbag_parts)
  if(v MATCHES "NOTFOUND$")
    set(RABRL_HAVE_ROSBAG OFF)
  endif()
endforeach()
add_library(rabrl_rosbag INTERFACE)
if(RABRL_HAVE_ROSBAG)
  target_include_directories(rabrl_rosbag SYSTEM INTERFACE ${ROSBAG_INCLUDE_DIR}
                             ${RABRL_ROSBAG_INCLUDES})
  target_link_libraries(rabrl_rosbag INTERFACE ${RABRL_ROSBAG_LIBS})
  target_compile_definitions(rabrl_rosbag INTERFACE RABRL_HAVE_ROSBAG)
  # The reader is a module that rabrl_io loads when a bag is read (src/io/bag_io.cpp): linking
  # the ROS libraries into every program cost each process ~10 ms of loading and 450 page
  # faults at start-up (docs/benchmarks.md). It sits beside the programs in the build tree.
  # ROS 1's message headers need C++17 (std::allocator<void>::rebind): its own target.
  add_library(rabrl_rosbag_reader MODULE src/io/ros_bag_reader.cpp)
  set_target_properties(rabrl_rosbag_reader PROPERTIES CXX_STANDARD 17
                        LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
  target_link_libraries(rabrl_rosbag_reader PRIVATE rabrl_rosbag)
  target_compile_definitions(rabrl_io PRIVATE RABRL_HAVE_ROSBAG
    RABRL_ROSBAG_MODULE_BUILT="$<TARGET_FILE:rabrl_rosbag_reader>")
  add_dependencies(rabrl_io rabrl_rosbag_reader)
  message(STATUS "rabrl: ROS 1 bag support on")
else()
  message(WARNING "rabrl: ROS 1 bag headers or libraries not found: `rabrl demos --bag` is off "
                  "(scripts/install-deps.sh installs them)")
endif()
# yaml-cpp: programs that set RABRL_STATIC_YAML (the command line) link its static archive
# where there is one (one shared object fewer to load); shared objects (the Python module) and
# the rest link libyaml-cpp.so (the archive is not position-independent throughout).
find_library(RABRL_YAML_CPP_STATIC libyaml-cpp.a)
# dlopen (OpenModule: the bag reader and MPI modules).
target_link_libraries(rabrl_io PUBLIC rabrl nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
if(RABRL_YAML_CPP_STATIC)
  target_include_directories(rabrl_io SYSTEM PRIVATE
                             $<TARGET_PROPERTY:yaml-cpp,INTERFACE_INCLUDE_DIRECTORIES>)
  target_link_libraries(rabrl_io PRIVATE
    $<IF:$<BOOL:$<TARGET_PROPERTY:RABRL_STATIC_YAML>>,${RABRL_YAML_CPP_STATIC},yaml-cpp>)
else()
  target_link_libraries(rabrl_io PRIVATE yaml-cpp)
endif()
# stb's headers only: its implementation is compiled in src/io/stb_impl.cpp (not libstb.so).
target_include_directories(rabrl_io PRIVATE ${STB_INCLUDE_DIRS})
set_source_files_properties(src/io/stb_impl.cpp PROPERTIES COMPILE_OPTIONS "-w")

add_executable(rabrl_cli
  apps/main.cpp
  apps/process_memory.cpp
  apps/cli_common.cpp
  apps/cmd_info.cpp
  apps/cmd_costmap.cpp
  apps/cmd_plan.cpp
  apps/cmd_primitives.cpp
  apps/cmd_uncertainty.cpp
  apps/cmd_plot.cpp
  apps/cmd_demos.cpp
  apps/cmd_crop.cpp
  apps/cmd_evaluate.cpp
  apps/cmd_likelihood.cpp
  apps/cmd_learn.cpp
  apps/cmd_reproduce.cpp
  apps/mpi_shards.cpp
)
set_target_properties(rabrl_cli PROPERTIES OUTPUT_NAME rabrl)
target_compile_definitions(rabrl_cli PRIVATE
  RABRL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
  RABRL_PYTHON="${Python3_EXECUTABLE}")
target_link_libraries(rabrl_cli PRIVATE rabrl_io CLI11::CLI11)
# The C++ runtime linked in: loading libstdc++.so took ~1.5 ms of every command's start-up
# (docs/benchmarks.md). Nothing the program loads shares C++ objects with it but the bag
# reader module, which passes plain strings and vectors allocated with malloc.
target_link_options(rabrl_cli PRIVATE -static-libstdc++ -static-libgcc)
set_target_properties(rabrl_cli PROPERTIES RABRL_STATIC_YAML ON)

# MPI, optional (docs/scale.md, "Sharding"): Debian's Open MPI (libopenmpi-dev, openmpi-bin).
# `mpirun -n N rabrl learn` deals the posterior's solves over the ranks. The program links no
# MPI library: librabrl_mpi.so, beside it, is loaded only when mpirun started the process
# (apps/mpi_shards.cpp), so that commands run without mpirun start as fast as before.
option(RABRL_WITH_MPI "Shard learn over MPI ranks when Open MPI is there" ON)
set(RABRL_HAVE_MPI OFF)
if(RABRL_WITH_MPI)
  find_package(MPI COMPONENTS CXX QUIET)
  if(MPI_CXX_FOUND)
    set(RABRL_HAVE_MPI ON)
  endif()
endif()
if(RABRL_HAVE_MPI)
  add_library(rabrl_mpi MODULE apps/mpi/mpi_module.cpp)
  set_target_properties(rabrl_mpi PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
  target_link_libraries(rabrl_mpi PRIVATE MPI::MPI_CXX)
  target_compile_definitions(rabrl_mpi PRIVATE OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
  target_compile_definitions(rabrl_cli PRIVATE RABRL_HAVE_MPI
    RABRL_MPI_MODULE_BUILT="$<TARGET_FILE:rabrl_mpi>")
  add_dependencies(rabrl_cli rabrl_mpi)
  find_program(RABRL_MPIRUN NAMES mpirun mpiexec)
  message(STATUS "rabrl: MPI sharding on (${MPI_CXX_LIBRARIES})")
else()
  message(WARNING "rabrl: Open MPI not found: `mpirun -n N rabrl learn` is off "
                  "(scripts/install-deps.sh installs libopenmpi-dev and openmpi-bin)")
endif()

# rabrl_node (ROS 1, optional; docs/ros.md): Debian's libroscpp-dev. The node is C++17 (ROS 1's
# message headers); it reaches rabrl through apps/ros/costmap_bridge.h, compiled as C++20.
option(RABRL_WITH_ROS_NODE "Build rabrl_node when roscpp is there" ON)
find_path(ROSCPP_INCLUDE_DIR ros/ros.h)
set(RABRL_ROSCPP_LIBS)
foreach(l roscpp rosconsole roscpp_serialization rostime cpp_common xmlrpcpp boost_system)
  find_library(RABRL_LIB_${l} ${l})
  list(APPEND RABRL_ROSCPP_LIBS ${RABRL_LIB_${l}})
endforeach()
set(RABRL_HAVE_ROSCPP ${RABRL_WITH_ROS_NODE})
set(rabrl_roscpp_parts ${ROSCPP_INCLUDE_DIR} ${NAV_MSGS_INCLUDE_DIR} ${RABRL_ROSCPP_LIBS})
foreach(v IN LISTS rabrl_roscpp_parts)
  if(v MATCHES "NOTFOUND$")
    set(RABRL_HAVE_ROSCPP OFF)
  endif()
endforeach()
if(RABRL_HAVE_ROSCPP)
  add_library(rabrl_ros_bridge STATIC apps/ros/costmap_bridge.cpp apps/cli_common.cpp
              apps/mpi_shards.cpp)
  target_link_libraries(rabrl_ros_bridge PRIVATE rabrl_io CLI11::CLI11)
  target_compile_definitions(rabrl_ros_bridge PRIVATE
    RABRL_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
    RABRL_PYTHON="${Python3_EXECUTABLE}")
  add_executable(rabrl_node apps/ros/rabrl_node.cpp)
  set_source_files_properties(apps/ros/rabrl_node.cpp PROPERTIES COMPILE_OPTIONS "-std=c++17")
  target_include_directories(rabrl_node SYSTEM PRIVATE ${ROSCPP_INCLUDE_DIR})
  target_link_libraries(rabrl_node PRIVATE rabrl_ros_bridge rabrl_io ${RABRL_ROSCPP_LIBS})
  install(TARGETS rabrl_node RUNTIME DESTINATION bin)
  message(STATUS "rabrl: rabrl_node (ROS 1) on")
else()
  message(WARNING "rabrl: roscpp not found: rabrl_node is off (scripts/install-deps.sh installs "
                  "libroscpp-dev)")
endif()

if(RABRL_BUILD_TESTS)
  enable_testing()
endif()
if(RABRL_BUILD_PYTHON)
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.6 CONFIG QUIET)
  if(Python3_Development.Module_FOUND AND pybind11_FOUND)
    # The extension module links the static libraries into a shared object.
    set_target_properties(rabrl rabrl_io PROPERTIES POSITION_INDEPENDENT_CODE ON)
    add_subdirectory(python)
  else()
    message(WARNING "python3-dev or pybind11-dev not found: the Python package is not built "
                    "(scripts/install-deps.sh installs them; -DRABRL_BUILD_PYTHON=OFF silences this)")
  endif()
endif()
if(RABRL_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(RABRL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
