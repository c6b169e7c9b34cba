# An outside project built against an installed ringjump (tests/package_test.sh).
cmake_minimum_required(VERSION 3.20)
project(ringjump_user LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(ringjump REQUIRED)
add_executable(user main.cpp)
target_link_libraries(user PRIVATE ringjump::sim ringjump::optim)
