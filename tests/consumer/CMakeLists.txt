# A controller-side project that uses an installed gpcomp, as a user's would. Built by the
# consumer tests (tests/CMakeLists.txt) against `cmake --install` of this build.
cmake_minimum_required(VERSION 3.25)
project(gpcomp_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)

# The runtime alone: what a controller links (no Ceres, no NLopt).
find_package(gpcomp 0.1 REQUIRED COMPONENTS runtime)
add_executable(runtime_consumer runtime_consumer.cpp)
target_link_libraries(runtime_consumer PRIVATE gpcomp::runtime)

# The table type and CSV alone (the runtime's dependencies only).
find_package(gpcomp 0.1 REQUIRED COMPONENTS table)
add_executable(table_consumer table_consumer.cpp)
target_link_libraries(table_consumer PRIVATE gpcomp::table)

# The training side too, under its name and under its earlier one (gpcomp::gpcomp).
find_package(gpcomp 0.1 REQUIRED)
add_executable(training_consumer training_consumer.cpp)
target_link_libraries(training_consumer PRIVATE gpcomp::train)
add_executable(training_consumer_old_name training_consumer.cpp)
target_link_libraries(training_consumer_old_name PRIVATE gpcomp::gpcomp)

# The URDF nominal model (needs orocos KDL and urdfdom where the consumer builds).
find_package(gpcomp 0.1 REQUIRED COMPONENTS dynamics)
add_executable(dynamics_consumer dynamics_consumer.cpp)
target_link_libraries(dynamics_consumer PRIVATE gpcomp::dynamics)

# The simulated plants and closed loops (Eigen and, through gpcomp::sim, gpcomp::table).
find_package(gpcomp 0.1 REQUIRED COMPONENTS sim)
add_executable(sim_consumer sim_consumer.cpp)
target_link_libraries(sim_consumer PRIVATE gpcomp::sim)
