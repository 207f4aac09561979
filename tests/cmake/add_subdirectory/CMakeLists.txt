# A project that vendors gbrl's source tree and uses it through add_subdirectory.
# tests/cmake/CMakeLists.txt configures, builds and runs it in a fresh binary directory.
cmake_minimum_required(VERSION 3.25)
project(gbrl_add_subdirectory_consumer LANGUAGES CXX)

set(GBRL_SOURCE_DIR "" CACHE PATH "gbrl's source tree")
if(NOT EXISTS "${GBRL_SOURCE_DIR}/CMakeLists.txt")
  message(FATAL_ERROR "GBRL_SOURCE_DIR ('${GBRL_SOURCE_DIR}') is not gbrl's source tree")
endif()
add_subdirectory("${GBRL_SOURCE_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/gbrl")

# gbrl is not the top-level project here, so its tests, examples, benchmarks and install rules
# must default to off, and so must the CUDA library (a consumer asks for it).
foreach(option IN ITEMS GBRL_BUILD_TESTS GBRL_BUILD_EXAMPLES GBRL_BUILD_BENCHMARKS GBRL_INSTALL GBRL_ENABLE_CUDA)
  if(${option})
    message(FATAL_ERROR "${option} is ON although gbrl is not the top-level project")
  endif()
endforeach()

# Consumers must not inherit gbrl's warnings or machine-specific flags.
get_target_property(gbrl_options gbrl::gbrl INTERFACE_COMPILE_OPTIONS)
if(gbrl_options AND gbrl_options MATCHES "-W|-march|-ffast-math")
  message(FATAL_ERROR "gbrl::gbrl pushes compile options into consumers: ${gbrl_options}")
endif()
# ... except the one that keeps results independent of the consumer's target: no fused multiply-adds.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang" AND NOT gbrl_options MATCHES "-ffp-contract=off")
  message(FATAL_ERROR "gbrl::gbrl does not give its consumers -ffp-contract=off: ${gbrl_options}")
endif()

# No CMAKE_CXX_STANDARD here: C++20 has to come from gbrl::gbrl's compile features.
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE gbrl::gbrl)
