cmake_minimum_required(VERSION 3.18)
project(sphtest_engine LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Eigen: a system install if there is one, else the headers cmeel-eigen puts
# under site-packages/cmeel.prefix (a build requirement in pyproject.toml).
find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
# pip's isolated build puts build requirements on sys.path, not in purelib: search it.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import os, sys; print(';'.join(os.path.join(p, 'cmeel.prefix') for p in sys.path if os.path.isdir(os.path.join(p, 'cmeel.prefix'))))"
  OUTPUT_VARIABLE CMEEL_PREFIXES OUTPUT_STRIP_TRAILING_WHITESPACE)
list(APPEND CMAKE_PREFIX_PATH ${CMEEL_PREFIXES})
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

execute_process(
  COMMAND "${Python_EXECUTABLE}" -m pybind11 --cmakedir
  OUTPUT_VARIABLE pybind11_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
find_package(pybind11 CONFIG REQUIRED)
find_package(OpenMP)

pybind11_add_module(_engine
  cpp/particles.cpp
  cpp/thread_placement.cpp
  cpp/hydro/timestep.cpp
  cpp/neighbours/cells.cpp
  cpp/neighbours/force_blocks.cpp
  cpp/neighbours/lists.cpp
  cpp/neighbours/scatter.cpp
  cpp/passes/density.cpp
  cpp/passes/marking.cpp
  cpp/passes/forces.cpp
  cpp/integrate/drift.cpp
  cpp/integrate/simulation.cpp
  cpp/bindings.cpp)
target_include_directories(_engine PRIVATE cpp)
target_link_libraries(_engine PRIVATE Eigen3::Eigen)
if(OpenMP_CXX_FOUND)
  target_link_libraries(_engine PRIVATE OpenMP::OpenMP_CXX)
endif()
# No FMA contraction: the same bits from the vector and the scalar loops. No
# trapping math (the engine reads no FP exception flags): lets the compiler turn
# the selects of the pair and kernel loops into vector blends; values unchanged.
target_compile_options(_engine PRIVATE -O3 -fno-math-errno -fno-trapping-math -ffp-contract=off -Wall -Wextra -Wno-unused-parameter)
# The engine is built where it runs (pip builds it from source), so it may use
# every instruction of this CPU (the vectorised neighbour selection and kernel
# sums run wider). Turn off to build a wheel for other machines:
#   pip install . -Ccmake.define.SPHTEST_NATIVE=OFF
option(SPHTEST_NATIVE "Compile the engine for the building machine's CPU (-march=native)" ON)
if(SPHTEST_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native SPHTEST_HAVE_MARCH_NATIVE)
  if(SPHTEST_HAVE_MARCH_NATIVE)
    target_compile_options(_engine PRIVATE -march=native)
  endif()
endif()
install(TARGETS _engine DESTINATION sphtest)
