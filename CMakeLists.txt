cmake_minimum_required(VERSION 3.18)
project(fwmav_swarm LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Eigen comes from PyPI's cmeel-eigen: its headers live under site-packages/cmeel.prefix.
find_package(Python COMPONENTS Interpreter Development.Module QUIET)
if(Python_Interpreter_FOUND)
  execute_process(COMMAND "${Python_EXECUTABLE}" -c "import cmeel, os; print(cmeel.__path__[0] + '.prefix')"
                  OUTPUT_VARIABLE _cmeel_prefix OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  execute_process(COMMAND "${Python_EXECUTABLE}" -c "import sysconfig, os; print(os.path.join(sysconfig.get_paths()['purelib'], 'cmeel.prefix'))"
                  OUTPUT_VARIABLE _cmeel_prefix2 OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  list(APPEND CMAKE_PREFIX_PATH "${_cmeel_prefix}" "${_cmeel_prefix2}")
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMP)

# -march=native: the engine vectorises for the CPU it is built on (about 12 % more vehicle-substeps/s
# here, docs/performance.md). Applied to every target alike (Eigen's alignment must agree across the
# core, the bindings and the tests). Turn it OFF for a wheel meant for other machines:
#   pip install . -C cmake.define.FWMAV_NATIVE=OFF
option(FWMAV_NATIVE "Compile for this machine's CPU (-march=native)" ON)
if(FWMAV_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native FWMAV_HAS_MARCH_NATIVE)
  if(FWMAV_HAS_MARCH_NATIVE)
    add_compile_options(-march=native)
  endif()
endif()

add_library(fwmav_core STATIC cpp/src/averaged.cpp cpp/src/dynamics.cpp cpp/src/inversion.cpp cpp/src/mocap.cpp cpp/src/mocap_fit.cpp cpp/src/neighbours.cpp cpp/src/neighbours_pairs.cpp cpp/src/pid.cpp cpp/src/engine.cpp cpp/src/thermal.cpp cpp/src/turbulence.cpp)
target_include_directories(fwmav_core PUBLIC cpp/include)
target_link_libraries(fwmav_core PUBLIC Eigen3::Eigen)
# -ffp-contract=fast: a * b + c as one fused multiply-add where the CPU has FMA (-march=native).
# The one-lane instantiation of the equations of motion is vector code too (a two-element vector,
# cpp/include/fwmav/pack.hpp), so the compiler contracts it as it contracts the kLanes-lane one and
# the two give bitwise the same trajectories (tests/test_lanes.py, cpp/tests/test_lanes.cpp); the
# gain is measured in docs/performance.md.
target_compile_options(fwmav_core PRIVATE -O3 -Wall -Wextra -ffp-contract=fast)
# ... except two kernels that must round every product and sum on its own as their twins do: the
# motion-capture fit (sensing.Sensors.read, NumPy; compared bit for bit in tests/test_sensor_bank.py)
# and the contact pairs and nearest useful distances (scipy's cKDTree.query_pairs, NumPy; tests/test_task.py)
set_source_files_properties(cpp/src/mocap_fit.cpp cpp/src/neighbours_pairs.cpp cpp/src/pid.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
# GCC: unroll the equations' small fixed-size loops over packs completely (the default limits leave
# the 6 x 6 factorization and the mass-matrix loops rolled: -4 % instructions; docs/performance.md)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(fwmav_core PRIVATE --param=max-completely-peeled-insns=800 --param=max-completely-peel-times=32)
endif()
if(OpenMP_CXX_FOUND)
  target_link_libraries(fwmav_core PUBLIC OpenMP::OpenMP_CXX)
endif()

option(FWMAV_BUILD_PYTHON "Build the Python extension" ON)
if(FWMAV_BUILD_PYTHON AND SKBUILD)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_engine cpp/bindings/module.cpp)
  target_link_libraries(_engine PRIVATE fwmav_core)
  install(TARGETS _engine DESTINATION fwmav_swarm)
  # the shipped scenarios (scenarios/*.yaml), so that `fwmav-swarm run pollination` works from any directory
  install(DIRECTORY scenarios/ DESTINATION fwmav_swarm/scenarios FILES_MATCHING PATTERN "*.yaml")
endif()

option(FWMAV_BUILD_TESTS "Build the C++ tests (needs doctest)" OFF)
if(FWMAV_BUILD_TESTS)
  enable_testing()
  find_package(doctest REQUIRED)
  add_executable(fwmav_tests cpp/tests/test_main.cpp cpp/tests/test_aero_thermal.cpp cpp/tests/test_dynamics.cpp
               cpp/tests/test_current_loop.cpp cpp/tests/test_lanes.cpp)
  target_include_directories(fwmav_tests PRIVATE cpp/tests)
  target_link_libraries(fwmav_tests PRIVATE fwmav_core doctest::doctest)
  include(doctest)
  doctest_discover_tests(fwmav_tests)
endif()

# Instruction-count benchmark (benchmarks/cpp/bench_substeps.cpp, for callgrind; docs/performance.md)
if(FWMAV_BUILD_TESTS)
  add_executable(bench_substeps benchmarks/cpp/bench_substeps.cpp)
  target_link_libraries(bench_substeps PRIVATE fwmav_core)
endif()
