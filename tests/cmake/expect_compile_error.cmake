# cmake -DBUILD_DIR=<top-level build tree> -DBUILD_TYPE=<config> -DCONTROL_TARGET=<target>
#       -DTARGET=<target> (-DCONCEPT=<concept name> | -DEXPECT_TEXT=<text>) -P expect_compile_error.cmake
#
# Passes only if CONTROL_TARGET (the same source made valid) builds, TARGET does not, and the
# compiler's error names CONCEPT together with an unsatisfied constraint, or contains EXPECT_TEXT
# (a static_assert's message). The control proves that the failure comes from what the test
# breaks, not from a broken command line.

foreach(variable IN ITEMS BUILD_DIR CONTROL_TARGET TARGET)
  if(NOT ${variable})
    message(FATAL_ERROR "expect_compile_error.cmake: ${variable} is not set")
  endif()
endforeach()
if(NOT CONCEPT AND NOT EXPECT_TEXT)
  message(FATAL_ERROR "expect_compile_error.cmake: set CONCEPT or EXPECT_TEXT")
endif()
set(config_args "")
if(BUILD_TYPE)
  set(config_args --config "${BUILD_TYPE}")
endif()

execute_process(COMMAND "${CMAKE_COMMAND}" --build "${BUILD_DIR}" --target "${CONTROL_TARGET}" ${config_args}
                RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE output)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "the control ${CONTROL_TARGET} does not build:\n${output}")
endif()

execute_process(COMMAND "${CMAKE_COMMAND}" --build "${BUILD_DIR}" --target "${TARGET}" ${config_args}
                RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE output)
if(result EQUAL 0)
  message(FATAL_ERROR "${TARGET} compiled, but it should have been rejected:\n${output}")
endif()
if(EXPECT_TEXT)
  string(FIND "${output}" "${EXPECT_TEXT}" found)
  if(found EQUAL -1)
    message(FATAL_ERROR "${TARGET} failed to compile, but the error does not say '${EXPECT_TEXT}':\n${output}")
  endif()
  message(STATUS "${TARGET} was rejected, saying '${EXPECT_TEXT}'")
  return()
endif()
# The concept's name as a word of a diagnostic, not as part of a path or a file name such as
# learners/tree_learner.hpp (the failtest sources' own names avoid the concept names).
if(NOT output MATCHES "(^|[^/\\\\A-Za-z0-9_])${CONCEPT}($|[^.A-Za-z0-9_])" OR NOT output MATCHES "[Cc]onstraint")
  message(FATAL_ERROR "${TARGET} failed to compile, but the error does not name the concept "
                      "'${CONCEPT}' and an unsatisfied constraint:\n${output}")
endif()
message(STATUS "${TARGET} was rejected, naming ${CONCEPT}")
