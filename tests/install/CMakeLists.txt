# A project outside drillsim that uses its installed libraries through find_package(drillsim).
cmake_minimum_required(VERSION 3.25)
project(drillsim_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(drillsim REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE drillsim::coupling drillsim::labtest)
