# The compiled core, rss_pin._native, from the C++ sources in rss_pin/_core (scikit-build-core runs
# this when the package is built: pip install ., pip install -e ., a wheel, make).
cmake_minimum_required(VERSION 3.18...3.31)
project(rss_pin_native LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# NumPy's C API: the bindings read their array arguments through it (rss_pin/_core/arrays.hpp)
find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
find_package(nanobind CONFIG REQUIRED)

# NOMINSIZE: optimise the bindings for speed, not size (each tick crosses them a dozen times)
nanobind_add_module(_native NB_STATIC NOMINSIZE
  rss_pin/_core/bindings.cpp
  rss_pin/_core/linalg.cpp
  rss_pin/_core/platform.cpp
  rss_pin/_core/allocation.cpp
  rss_pin/_core/simulator.cpp
  rss_pin/_core/hardware.cpp
  rss_pin/_core/zerog.cpp)
target_include_directories(_native PRIVATE ${Python_NumPy_INCLUDE_DIRS})
# no fused multiply-adds: the same digits on every x86-64 and ARM machine, as NumPy's own loops give
target_compile_options(_native PRIVATE -O3 -ffp-contract=off -Wall -Wextra -Wno-unused-parameter)
install(TARGETS _native LIBRARY DESTINATION rss_pin)
