add_executable(supervised_regression supervised_regression.cpp)
target_link_libraries(supervised_regression PRIVATE gbrl::gbrl gbrl_warnings)

# `cmake --workflow --preset example` builds and runs the main example through this target.
add_custom_target(run_example COMMAND supervised_regression ${CMAKE_BINARY_DIR}/example_out
                  DEPENDS supervised_regression USES_TERMINAL
                  COMMENT "Running the supervised regression example")
