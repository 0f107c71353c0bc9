find_package(benchmark REQUIRED)
foreach(b bench_planner bench_solver)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${b}.cpp)
    add_executable(${b} ${b}.cpp)
    target_link_libraries(${b} PRIVATE rabrl_io benchmark::benchmark)
    target_compile_definitions(${b} PRIVATE RABRL_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../tests/data")
  endif()
endforeach()

add_executable(solve_map solve_map.cpp)
target_link_libraries(solve_map PRIVATE rabrl_io)

# The model issue's study on Warcraft III maps (bench/wc3_study.sh runs it).
add_executable(wc3_study wc3_study.cpp)
target_link_libraries(wc3_study PRIVATE rabrl_io)

# The lattice planner at 1024^2 beside grid A* (docs/benchmarks.md).
add_executable(lattice_bench lattice_bench.cpp)
target_link_libraries(lattice_bench PRIVATE rabrl)
# The posterior's batched solves against map size, geometric and cost orders.
add_executable(sweep_order_bench sweep_order_bench.cpp)
target_link_libraries(sweep_order_bench PRIVATE rabrl)
# The target-cell stopping rule's error against solves to 1e-12 (docs/benchmarks.md).
add_executable(stopping_rule_study stopping_rule_study.cpp ../tests/test_util.cpp)
target_link_libraries(stopping_rule_study PRIVATE rabrl Eigen3::Eigen)
