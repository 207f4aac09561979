# cmake -DBUILD_DIR=<gbrl build tree> -DPREFIX=<prefix> -DBUILD_TYPE=<config> -P install_gbrl.cmake
#
# Installs gbrl from its build tree into an empty PREFIX (a stale header left there by an earlier
# run must not make the find_package consumer pass) and checks that the package files arrived.

file(REMOVE_RECURSE "${PREFIX}")
set(config_args "")
if(BUILD_TYPE)
  set(config_args --config "${BUILD_TYPE}")
endif()
execute_process(COMMAND "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${PREFIX}" ${config_args}
                RESULT_VARIABLE result)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "cmake --install ${BUILD_DIR} --prefix ${PREFIX} failed (${result})")
endif()

foreach(pattern IN ITEMS "*/cmake/gbrl/gbrlConfig.cmake" "*/cmake/gbrl/gbrlConfigVersion.cmake"
                         "*/cmake/gbrl/gbrlTargets.cmake" "include/gbrl/gbrl.hpp")
  file(GLOB_RECURSE found RELATIVE "${PREFIX}" "${PREFIX}/${pattern}")
  if(NOT found)
    message(FATAL_ERROR "the install into ${PREFIX} has no ${pattern}")
  endif()
endforeach()
