# Top level, driven by scikit-build-core: the core library plus the nanobind extension
# forceguide._core, installed into the forceguide package.
cmake_minimum_required(VERSION 3.18)
project(forceguide LANGUAGES CXX)

add_subdirectory(core)

find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(nanobind CONFIG REQUIRED)

nanobind_add_module(_core NB_STATIC python/bindings/core_bindings.cpp)
target_link_libraries(_core PRIVATE forceguide_core)
install(TARGETS _core LIBRARY DESTINATION forceguide)

# The benchmark workload (core/bench), for `forceguide bench` only: a module of its own, so that
# forceguide._core, which every controller imports, carries no benchmark code.
nanobind_add_module(_bench NB_STATIC python/bindings/bench_bindings.cpp)
target_link_libraries(_bench PRIVATE forceguide_core)
target_include_directories(_bench PRIVATE core/bench)
install(TARGETS _bench LIBRARY DESTINATION forceguide)
