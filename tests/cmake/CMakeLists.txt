# Packaging tests: gbrl used through add_subdirectory and through find_package,
# every public header compiling on its own, two translation units including everything linked
# together, and concepts rejecting a wrong policy with a readable error. ctest -L packaging runs them.

set(gbrl_include_dir "${gbrl_SOURCE_DIR}/include")

# --- Every public header compiles on its own -------------------------------------------------------
# One generated translation unit per header under include/gbrl (detail/ excluded: users never
# include those), all in one object library of the normal build, so a header that is not
# self-contained breaks the build. Each includes its header twice, which checks #pragma once too.
file(GLOB_RECURSE gbrl_public_headers RELATIVE "${gbrl_include_dir}" CONFIGURE_DEPENDS
     "${gbrl_include_dir}/gbrl/*.hpp")
list(FILTER gbrl_public_headers EXCLUDE REGEX "(^|/)detail/")
list(SORT gbrl_public_headers)
set(gbrl_header_sources "")
foreach(header IN LISTS gbrl_public_headers)
  string(REGEX REPLACE "\\.hpp$" ".cpp" source "${CMAKE_CURRENT_BINARY_DIR}/headers/${header}")
  # file(CONFIGURE) rewrites only on change, so reconfiguring does not rebuild every header.
  file(CONFIGURE OUTPUT "${source}" CONTENT "#include <@header@>\n#include <@header@>\n" @ONLY)
  list(APPEND gbrl_header_sources "${source}")
endforeach()
add_library(gbrl_header_check OBJECT ${gbrl_header_sources})
target_link_libraries(gbrl_header_check PRIVATE gbrl::gbrl gbrl_warnings)

# --- Two translation units including everything, linked together -----------------------------------
add_executable(gbrl_link_test link/link_a.cpp link/link_b.cpp)
target_link_libraries(gbrl_link_test PRIVATE gbrl::gbrl gbrl_warnings)
add_test(NAME packaging.link_two_units COMMAND gbrl_link_test)

# --- Concepts reject a wrong policy, naming the concept ----------------------------------------------
# Each case is a source built twice: with a wrong policy (outside the normal build; the test builds
# it and expects a compile error naming the concept), and with GBRL_FAILTEST_VALID (the control,
# part of the normal build and rebuilt by the test first, so a broken command line cannot pass).
function(gbrl_add_failtest source concept)
  get_filename_component(case "${source}" NAME_WE)
  add_library(gbrl_failtest_${case} OBJECT EXCLUDE_FROM_ALL "${source}")
  add_library(gbrl_failtest_${case}_control OBJECT "${source}")
  target_compile_definitions(gbrl_failtest_${case}_control PRIVATE GBRL_FAILTEST_VALID)
  foreach(target IN ITEMS gbrl_failtest_${case} gbrl_failtest_${case}_control)
    target_link_libraries(${target} PRIVATE gbrl::gbrl gbrl_warnings)
  endforeach()
  add_test(NAME packaging.failtest.${concept}
           COMMAND "${CMAKE_COMMAND}" "-DBUILD_DIR=${CMAKE_BINARY_DIR}" "-DBUILD_TYPE=$<CONFIG>"
                   "-DCONTROL_TARGET=gbrl_failtest_${case}_control" "-DTARGET=gbrl_failtest_${case}"
                   "-DCONCEPT=${concept}" -P "${CMAKE_CURRENT_SOURCE_DIR}/expect_compile_error.cmake")
  # Both build in the one top-level build tree; two build tools there at once may trip each other.
  set_tests_properties(packaging.failtest.${concept} PROPERTIES RESOURCE_LOCK gbrl_build_tree)
endfunction()
gbrl_add_failtest(failtest/wrong_criterion.cpp split_criterion)
gbrl_add_failtest(failtest/wrong_learner.cpp tree_learner)

# A checkpoint of an environment without a portable JSON state: vector_env::snapshot()'s static_assert.
add_library(gbrl_failtest_snapshot_without_state OBJECT EXCLUDE_FROM_ALL failtest/snapshot_without_state.cpp)
add_library(gbrl_failtest_snapshot_without_state_control OBJECT failtest/snapshot_without_state.cpp)
target_compile_definitions(gbrl_failtest_snapshot_without_state_control PRIVATE GBRL_FAILTEST_VALID)
foreach(target IN ITEMS gbrl_failtest_snapshot_without_state gbrl_failtest_snapshot_without_state_control)
  target_link_libraries(${target} PRIVATE gbrl::gbrl gbrl_warnings)
endforeach()
add_test(NAME packaging.failtest.snapshot_without_state
         COMMAND "${CMAKE_COMMAND}" "-DBUILD_DIR=${CMAKE_BINARY_DIR}" "-DBUILD_TYPE=$<CONFIG>"
                 "-DCONTROL_TARGET=gbrl_failtest_snapshot_without_state_control"
                 "-DTARGET=gbrl_failtest_snapshot_without_state"
                 "-DEXPECT_TEXT=needs an environment with a portable JSON state"
                 -P "${CMAKE_CURRENT_SOURCE_DIR}/expect_compile_error.cmake")
set_tests_properties(packaging.failtest.snapshot_without_state PROPERTIES RESOURCE_LOCK gbrl_build_tree)

# --- Consumer projects -----------------------------------------------------------------------------
# Each is configured in a fresh directory under this build tree with this build's generator, C++
# compiler and configuration, and the dependency locations this build found, then built and run.
set(gbrl_consumer_configure_args -G "${CMAKE_GENERATOR}" "-DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}"
                                 "-DEigen3_DIR=${Eigen3_DIR}" "-Dnlohmann_json_DIR=${nlohmann_json_DIR}")
if(CMAKE_GENERATOR_PLATFORM)
  list(APPEND gbrl_consumer_configure_args -A "${CMAKE_GENERATOR_PLATFORM}")
endif()
if(CMAKE_GENERATOR_TOOLSET)
  list(APPEND gbrl_consumer_configure_args -T "${CMAKE_GENERATOR_TOOLSET}")
endif()
foreach(variable IN ITEMS CMAKE_MAKE_PROGRAM CMAKE_TOOLCHAIN_FILE)
  if(${variable})
    list(APPEND gbrl_consumer_configure_args "-D${variable}=${${variable}}")
  endif()
endforeach()

# gbrl_add_consumer_test(<name> <source dir> [<consumer -D arguments>...])
function(gbrl_add_consumer_test name source_dir)
  set(parameters "${CMAKE_CURRENT_BINARY_DIR}/${name}_parameters.cmake")
  set(content "set(SOURCE_DIR [==[${source_dir}]==])\n"
              "set(BINARY_DIR [==[${CMAKE_CURRENT_BINARY_DIR}/${name}]==])\n"
              "set(PROGRAM consumer)\n"
              "set(EXECUTABLE_SUFFIX [==[${CMAKE_EXECUTABLE_SUFFIX}]==])\n"
              "set(CONFIGURE_ARGS\n")
  foreach(argument IN LISTS gbrl_consumer_configure_args ARGN)
    list(APPEND content "  [==[${argument}]==]\n")
  endforeach()
  list(APPEND content ")\n")
  string(CONCAT content ${content})
  file(WRITE "${parameters}" "${content}")
  add_test(NAME packaging.${name}
           COMMAND "${CMAKE_COMMAND}" "-DPARAMETERS=${parameters}" "-DBUILD_TYPE=$<CONFIG>"
                   -P "${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake")
endfunction()

gbrl_add_consumer_test(add_subdirectory "${CMAKE_CURRENT_SOURCE_DIR}/add_subdirectory"
                       "-DGBRL_SOURCE_DIR=${gbrl_SOURCE_DIR}")

if(GBRL_INSTALL)
  # Install this build tree into a prefix of its own, then build the find_package consumer on it.
  set(gbrl_test_prefix "${CMAKE_CURRENT_BINARY_DIR}/prefix")
  add_test(NAME packaging.install
           COMMAND "${CMAKE_COMMAND}" "-DBUILD_DIR=${gbrl_BINARY_DIR}" "-DPREFIX=${gbrl_test_prefix}"
                   "-DBUILD_TYPE=$<CONFIG>" -P "${CMAKE_CURRENT_SOURCE_DIR}/install_gbrl.cmake")
  set_tests_properties(packaging.install PROPERTIES FIXTURES_SETUP gbrl_installed)
  gbrl_add_consumer_test(find_package "${CMAKE_CURRENT_SOURCE_DIR}/find_package"
                         "-DCMAKE_PREFIX_PATH=${gbrl_test_prefix}" "-DGBRL_EXPECTED_PREFIX=${gbrl_test_prefix}")
  set_tests_properties(packaging.find_package PROPERTIES FIXTURES_REQUIRED gbrl_installed)
else()
  message(STATUS "gbrl: GBRL_INSTALL is off, so the find_package consumer test is not added")
endif()

get_property(gbrl_packaging_tests DIRECTORY PROPERTY TESTS)
set_tests_properties(${gbrl_packaging_tests} PROPERTIES LABELS packaging TIMEOUT 300)
