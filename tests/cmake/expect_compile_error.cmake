# cmake -DBUILD_DIR=<top-level build tree> -DBUILD_TYPE=<config> -DCONTROL_TARGET=<target>
#       -DTARGET=<target> -DCONCEPT=<concept name> -P expect_compile_error.cmake
#
# Passes only if CONTROL_TARGET (the same source with a valid policy) builds, TARGET does not, and
# the compiler's error names CONCEPT together with an unsatisfied constraint. The control proves
# that the failure comes from the policy, not from a broken command line.

foreach(variable IN ITEMS BUILD_DIR CONTROL_TARGET TARGET CONCEPT)
  if(NOT ${variable})
    message(FATAL_ERROR "expect_compile_error.cmake: ${variable} is not set")
  endif()
endforeach()
set(config_args "")
if(BUILD_TYPE)
  set(config_args --config "${BUILD_TYPE}")
endif()

execute_process(COMMAND "${CMAKE_COMMAND}" --build "${BUILD_DIR}" --target "${CONTROL_TARGET}" ${config_args}
                RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE output)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "the control ${CONTROL_TARGET}, with a valid policy, does not build:\n${output}")
endif()

execute_process(COMMAND "${CMAKE_COMMAND}" --build "${BUILD_DIR}" --target "${TARGET}" ${config_args}
                RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE output)
if(result EQUAL 0)
  message(FATAL_ERROR "${TARGET} compiled, but its wrong policy should have been rejected:\n${output}")
endif()
# The concept's name as a word of a diagnostic, not as part of a path or a file name such as
# learners/tree_learner.hpp (the failtest sources' own names avoid the concept names).
if(NOT output MATCHES "(^|[^/\\\\A-Za-z0-9_])${CONCEPT}($|[^.A-Za-z0-9_])" OR NOT output MATCHES "[Cc]onstraint")
  message(FATAL_ERROR "${TARGET} failed to compile, but the error does not name the concept "
                      "'${CONCEPT}' and an unsatisfied constraint:\n${output}")
endif()
message(STATUS "${TARGET} was rejected, naming ${CONCEPT}")
