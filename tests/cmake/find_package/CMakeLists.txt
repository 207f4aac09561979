# A project that uses an installed gbrl through find_package.
# tests/cmake/CMakeLists.txt installs gbrl into a prefix, then configures, builds and runs this
# project in a fresh binary directory with CMAKE_PREFIX_PATH pointing at that prefix.
cmake_minimum_required(VERSION 3.25)
project(gbrl_find_package_consumer LANGUAGES CXX)

find_package(gbrl 0.1 REQUIRED CONFIG)

# The test names the prefix it installed into, so that a gbrl installed elsewhere on the machine, or
# include paths that still point into the source tree, cannot make this project pass.
set(GBRL_EXPECTED_PREFIX "" CACHE PATH "Where gbrl must have been found (empty: anywhere)")
if(GBRL_EXPECTED_PREFIX)
  file(REAL_PATH "${GBRL_EXPECTED_PREFIX}" expected_prefix)
  get_target_property(gbrl_includes gbrl::gbrl INTERFACE_INCLUDE_DIRECTORIES)
  foreach(path IN LISTS gbrl_DIR gbrl_includes)
    file(REAL_PATH "${path}" real_path)
    cmake_path(IS_PREFIX expected_prefix "${real_path}" NORMALIZE inside)
    if(NOT inside)
      message(FATAL_ERROR "gbrl path '${path}' is not inside the expected prefix '${expected_prefix}'")
    endif()
  endforeach()
endif()

# Consumers must not inherit gbrl's warnings or machine-specific flags.
get_target_property(gbrl_options gbrl::gbrl INTERFACE_COMPILE_OPTIONS)
if(gbrl_options AND gbrl_options MATCHES "-W|-march|-ffast-math")
  message(FATAL_ERROR "gbrl::gbrl pushes compile options into consumers: ${gbrl_options}")
endif()

# No CMAKE_CXX_STANDARD here: C++20 has to come from gbrl::gbrl's compile features.
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE gbrl::gbrl)
