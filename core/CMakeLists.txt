# The forceguide C++ core: a static library (standard library only), its GoogleTest suite and
# its benchmark. Built on its own (`cmake -S core`) for the C++ tests, or as part of the Python
# package by the top-level CMakeLists.txt.
cmake_minimum_required(VERSION 3.18)
project(forceguide_core LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(FORCEGUIDE_BUILD_TESTS "Build the GoogleTest suite" OFF)
option(FORCEGUIDE_BUILD_BENCH "Build the C++ benchmark" OFF)
option(FORCEGUIDE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# Warnings are errors for us (`make test` and CI turn this on), never in a user's pip install,
# where a newer compiler's new warning must not stop the build.
option(FORCEGUIDE_WERROR "Treat compiler warnings as errors" OFF)

if(FORCEGUIDE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

file(GLOB FORCEGUIDE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(forceguide_core STATIC ${FORCEGUIDE_SOURCES})
target_include_directories(forceguide_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
set(FORCEGUIDE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion)
if(FORCEGUIDE_WERROR)
  list(APPEND FORCEGUIDE_WARNINGS -Werror)
endif()
target_compile_options(forceguide_core PRIVATE ${FORCEGUIDE_WARNINGS})
# The core never reads errno: without it, square roots inline and vectorise (the occupancy map's
# distances), and a sine and cosine of one angle share one call. The values are the same,
# correctly rounded either way (2.4 % fewer instructions per Controller tick).
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(forceguide_core PRIVATE -fno-math-errno)
endif()

if(FORCEGUIDE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB FORCEGUIDE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/*.cpp)
  add_executable(forceguide_tests ${FORCEGUIDE_TESTS})
  target_link_libraries(forceguide_tests PRIVATE forceguide_core GTest::gtest GTest::gtest_main)
  include(GoogleTest)
  gtest_discover_tests(forceguide_tests DISCOVERY_TIMEOUT 60)
  # The fuzzer (core/fuzz): a short run with the tests (plain, and under the sanitizers in
  # `make test`), a long one with `make fuzz`.
  add_executable(forceguide_fuzz ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_core.cpp)
  target_link_libraries(forceguide_fuzz PRIVATE forceguide_core)
  target_compile_options(forceguide_fuzz PRIVATE ${FORCEGUIDE_WARNINGS})
  add_test(NAME fuzz.short COMMAND forceguide_fuzz 20000 1)
endif()

if(FORCEGUIDE_BUILD_BENCH)
  add_executable(forceguide_bench ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_controller.cpp)
  target_link_libraries(forceguide_bench PRIVATE forceguide_core)
endif()
