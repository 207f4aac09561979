# cmake -DBUILD_DIR=<top-level build tree> -DBUILD_TYPE=<config> -DCONTROL_TARGET=<target>
#       -DTARGET=<target> -P expect_link_message.cmake
#
# Passes only if CONTROL_TARGET (the same source on the cpu backend) builds and TARGET (the cuda
# backend without gbrl::cuda linked) fails with the message that names the target to link.

foreach(variable IN ITEMS BUILD_DIR CONTROL_TARGET TARGET)
  if(NOT ${variable})
    message(FATAL_ERROR "expect_link_message.cmake: ${variable} is not set")
  endif()
endforeach()
set(config_args "")
if(BUILD_TYPE)
  set(config_args --config "${BUILD_TYPE}")
endif()
execute_process(COMMAND "${CMAKE_COMMAND}" --build "${BUILD_DIR}" --target "${CONTROL_TARGET}" ${config_args}
                RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE output)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "the control ${CONTROL_TARGET}, on the cpu backend, does not build:\n${output}")
endif()
execute_process(COMMAND "${CMAKE_COMMAND}" --build "${BUILD_DIR}" --target "${TARGET}" ${config_args}
                RESULT_VARIABLE result OUTPUT_VARIABLE output ERROR_VARIABLE output)
if(result EQUAL 0)
  message(FATAL_ERROR "${TARGET} compiled, but the cuda backend without gbrl::cuda should be rejected:\n${output}")
endif()
string(FIND "${output}" "target_link_libraries(<target> PRIVATE gbrl::cuda)" found)
if(found EQUAL -1)
  message(FATAL_ERROR "${TARGET} failed to compile, but the error does not say to link gbrl::cuda:\n${output}")
endif()
message(STATUS "${TARGET} was rejected with the message naming gbrl::cuda")
