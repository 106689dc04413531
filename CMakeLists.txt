# Top level, driven by scikit-build-core: the core library plus the nanobind extension
# forceguide._core, installed into the forceguide package.
cmake_minimum_required(VERSION 3.18)
project(forceguide LANGUAGES CXX)

add_subdirectory(core)

find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(nanobind CONFIG REQUIRED)

nanobind_add_module(_core NB_STATIC python/bindings/core_bindings.cpp)
target_link_libraries(_core PRIVATE forceguide_core)
target_include_directories(_core PRIVATE core/bench)
install(TARGETS _core LIBRARY DESTINATION forceguide)
