# A template robot built against the installed robot SDK (docs/robots.md):
#
#   cmake --install BUILD --component robot --prefix ~/iac-sdk   (in the iac repository)
#   cmake -S examples/robot -B build-robot -DCMAKE_PREFIX_PATH=~/iac-sdk
#   cmake --build build-robot
#   build-robot/my-robot --help
#
# Copy this folder out of the repository, rename the program, and replace the
# toy world in main.cc with the robot's drivers.
cmake_minimum_required(VERSION 3.25)
project(my_robot LANGUAGES CXX)

find_package(iac_robot 0.1 REQUIRED)

add_executable(my-robot main.cc)
target_link_libraries(my-robot PRIVATE iac::robot)
