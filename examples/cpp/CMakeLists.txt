# A program that uses emff as an installed package: find_package(emff) and the target emff::emff, nothing else.
#   cmake -S examples/cpp -B build/example -DCMAKE_PREFIX_PATH=<emff's install prefix>
#   cmake --build build/example && build/example/spin_analysis [scenario.toml]
cmake_minimum_required(VERSION 3.25)
project(emff_spin_analysis LANGUAGES CXX)

find_package(emff 0.1 CONFIG REQUIRED)

add_executable(spin_analysis spin_analysis.cpp)
target_link_libraries(spin_analysis PRIVATE emff::emff)
target_compile_features(spin_analysis PRIVATE cxx_std_20)
