# cmake -DPARAMETERS=<file> -DBUILD_TYPE=<config> -P run_consumer.cmake
#
# Configures a consumer project in a fresh binary directory, builds it and runs its program.
# PARAMETERS is written by tests/cmake/CMakeLists.txt and sets SOURCE_DIR, BINARY_DIR, PROGRAM,
# EXECUTABLE_SUFFIX and CONFIGURE_ARGS (generator, compiler, dependency locations, the consumer's
# own variables). BUILD_TYPE is the outer build's configuration; Release when empty.

if(NOT PARAMETERS OR NOT EXISTS "${PARAMETERS}")
  message(FATAL_ERROR "run_consumer.cmake: PARAMETERS ('${PARAMETERS}') is not a file")
endif()
include("${PARAMETERS}")
if(NOT BUILD_TYPE)
  set(BUILD_TYPE Release)
endif()

function(run_step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE result)
  if(NOT result EQUAL 0)
    message(FATAL_ERROR "${what} failed (${result}): ${ARGN}")
  endif()
endfunction()

# Fresh every time: a cache left by an earlier run (another compiler, another gbrl) must not leak in.
file(REMOVE_RECURSE "${BINARY_DIR}")
run_step("configuring the consumer" "${CMAKE_COMMAND}" -S "${SOURCE_DIR}" -B "${BINARY_DIR}" ${CONFIGURE_ARGS}
         "-DCMAKE_BUILD_TYPE=${BUILD_TYPE}")
run_step("building the consumer" "${CMAKE_COMMAND}" --build "${BINARY_DIR}" --config "${BUILD_TYPE}" --parallel 2)

# Single-config generators put the program at the top, multi-config ones under the configuration.
set(program "")
foreach(candidate IN ITEMS "${BINARY_DIR}/${PROGRAM}${EXECUTABLE_SUFFIX}"
                           "${BINARY_DIR}/${BUILD_TYPE}/${PROGRAM}${EXECUTABLE_SUFFIX}")
  if(EXISTS "${candidate}")
    set(program "${candidate}")
    break()
  endif()
endforeach()
if(NOT program)
  message(FATAL_ERROR "the consumer built, but its program '${PROGRAM}' is not in ${BINARY_DIR}")
endif()
run_step("running the consumer" "${program}")
