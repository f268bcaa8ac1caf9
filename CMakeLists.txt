# parasafe._core: the compiled real-time core (docs/core.md). Built by scikit-build-core from
# `pip install`. src/core/tests holds the C++ tests (PARASAFE_CPP_TESTS below), which the Python tests build.
cmake_minimum_required(VERSION 3.18...3.31)
project(parasafe_core LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)

# Eigen from the cmeel-eigen wheel: its prefix sits beside the `cmeel` package in the
# site-packages of the interpreter that runs the build (under pip's build isolation, the isolated one)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import cmeel, pathlib; print(pathlib.Path(cmeel.__file__).resolve().parent.parent / 'cmeel.prefix')"
  OUTPUT_VARIABLE CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
find_package(Eigen3 3.4 REQUIRED NO_MODULE PATHS "${CMEEL_PREFIX}" NO_DEFAULT_PATH)

# Ruckig's C++ library from the ruckig wheel (its headers and static library sit in the site-packages
# it is installed to): the cycle plans reaction trajectories with it. Not its CMake target, which
# asks for C++20 and the cloud client's definitions: the core uses the header templates with a fixed
# number of degrees of freedom (arrays, no heap) and links only the profile solvers, which do not
# depend on either.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import ruckig, pathlib; print(pathlib.Path(ruckig.__file__).resolve().parent)"
  OUTPUT_VARIABLE RUCKIG_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
find_path(RUCKIG_INCLUDE_DIR ruckig/ruckig.hpp PATHS "${RUCKIG_PREFIX}/include" NO_DEFAULT_PATH REQUIRED)
find_library(RUCKIG_LIBRARY NAMES ruckig PATHS "${RUCKIG_PREFIX}/lib64" "${RUCKIG_PREFIX}/lib" NO_DEFAULT_PATH REQUIRED)

file(GLOB CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/core/*.cpp")
add_library(parasafe_core STATIC ${CORE_SOURCES})
target_include_directories(parasafe_core PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/src/core/include")
find_package(Threads REQUIRED)  # the real-time loop's own thread
target_include_directories(parasafe_core SYSTEM PRIVATE "${RUCKIG_INCLUDE_DIR}")
# the C++ runtime before Ruckig's archive: its cloud client's object defines copies of std::string
# members (a newer compiler's), and the linker would take that object for them and then miss the
# newer runtime's symbols it needs; resolved from the runtime first, only the solvers are taken
target_link_libraries(parasafe_core PUBLIC Eigen3::Eigen Threads::Threads stdc++ "${RUCKIG_LIBRARY}")
# strict IEEE arithmetic (no -ffast-math): the core's results equal the reference's to rounding
target_compile_options(parasafe_core PRIVATE -Wall -Wextra -Wpedantic -Werror=return-type)

option(PARASAFE_PYTHON_MODULE "build the nanobind module parasafe._core" ON)
if(PARASAFE_PYTHON_MODULE)
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
    OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
  find_package(nanobind CONFIG REQUIRED)
  file(GLOB BINDING_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/core/bindings/*.cpp")
  nanobind_add_module(_core NB_STATIC ${BINDING_SOURCES})
  target_link_libraries(_core PRIVATE parasafe_core)
  install(TARGETS _core LIBRARY DESTINATION parasafe)
endif()

# the C++ tests of src/core/tests (make cpp-test; tests/test_bridge_realtime.py builds them too)
option(PARASAFE_CPP_TESTS "build the C++ tests in src/core/tests" OFF)
if(PARASAFE_CPP_TESTS)
  # their configuration is parasafe's defaults, written by Python at each build (a default is
  # declared once, in control.settings and the robot file; the script rewrites an unchanged file not)
  if(NOT Python_EXECUTABLE)
    message(FATAL_ERROR "the C++ tests need -DPython_EXECUTABLE=<the python with parasafe installed>")
  endif()
  set(TEST_CONFIG "${CMAKE_CURRENT_BINARY_DIR}/generated/parasafe_test_config.hpp")
  add_custom_target(parasafe_test_config
    COMMAND "${Python_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/scripts/core_test_config.py" "${TEST_CONFIG}"
    BYPRODUCTS "${TEST_CONFIG}"
    COMMENT "the C++ tests' configuration from parasafe's defaults")
  file(GLOB CPP_TESTS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/core/tests/test_*.cpp")
  foreach(test_source ${CPP_TESTS})
    get_filename_component(test_name "${test_source}" NAME_WE)
    add_executable(${test_name} "${test_source}")
    target_link_libraries(${test_name} PRIVATE parasafe_core)
    target_include_directories(${test_name} PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/generated")
    add_dependencies(${test_name} parasafe_test_config)
  endforeach()
endif()
