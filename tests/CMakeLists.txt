find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(gbrl_test_main OBJECT test_main.cpp)
target_link_libraries(gbrl_test_main PUBLIC Catch2::Catch2)

file(GLOB_RECURSE GBRL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*_test.cpp)
add_executable(gbrl_tests ${GBRL_TEST_SOURCES})
# Shared helpers: #include "support/test_support.hpp" (the glob above takes only *_test.cpp).
target_include_directories(gbrl_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gbrl_tests PRIVATE gbrl_test_main gbrl::gbrl gbrl_warnings Catch2::Catch2)
catch_discover_tests(gbrl_tests)
add_subdirectory(cmake)
add_subdirectory(gbrl_train)
