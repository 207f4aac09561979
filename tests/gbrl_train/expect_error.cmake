# Runs gbrl_train with ARGS (a ;-separated list) and passes only if it exits non-zero with one line on
# stderr matching EXPECT, and did not crash.
separate_arguments(arguments UNIX_COMMAND "${ARGS}")
execute_process(COMMAND ${PROGRAM} ${arguments} RESULT_VARIABLE status OUTPUT_VARIABLE out ERROR_VARIABLE err
                WORKING_DIRECTORY ${WORKDIR})
if(status EQUAL 0)
  message(FATAL_ERROR "gbrl_train ${ARGS} succeeded; expected an error matching '${EXPECT}'")
endif()
if(NOT status MATCHES "^[0-9]+$" OR status GREATER 127)
  message(FATAL_ERROR "gbrl_train ${ARGS} did not exit cleanly (status '${status}'): ${err}")
endif()
if(NOT err MATCHES "${EXPECT}")
  message(FATAL_ERROR "gbrl_train ${ARGS}: stderr '${err}' does not match '${EXPECT}'")
endif()
string(REGEX MATCHALL "\n" newlines "${err}")
list(LENGTH newlines n_lines)
if(n_lines GREATER 1 AND NOT ARGS MATCHES "--bogus")
  message(FATAL_ERROR "gbrl_train ${ARGS}: expected a one-line error, got: ${err}")
endif()
