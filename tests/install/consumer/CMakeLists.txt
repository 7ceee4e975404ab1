# A C program that uses ProbeTool as an installed library (ctest install.consumer).
cmake_minimum_required(VERSION 3.20)
project(probetool_consumer LANGUAGES C)
find_package(ProbeTool 0.1 REQUIRED)
add_executable(probetool_consumer main.c)
target_link_libraries(probetool_consumer PRIVATE ProbeTool::probetool)
