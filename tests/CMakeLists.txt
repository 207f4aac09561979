find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(gbrl_test_main OBJECT test_main.cpp)
target_link_libraries(gbrl_test_main PUBLIC Catch2::Catch2)
# The main must see the tests' standard: Catch2 declares StringMaker<std::string_view> only under
# C++17 or later, so a main compiled in the compiler's default (C++14 for Clang 14) leaves it undefined.
target_compile_features(gbrl_test_main PUBLIC cxx_std_20)

file(GLOB_RECURSE GBRL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*_test.cpp)
add_executable(gbrl_tests ${GBRL_TEST_SOURCES})
# Shared helpers: #include "support/test_support.hpp" (the glob above takes only *_test.cpp).
target_include_directories(gbrl_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gbrl_tests PRIVATE gbrl_test_main gbrl::gbrl gbrl_warnings Catch2::Catch2)
if(TARGET gbrl::box2d_envs) # the lunar landers' tests (rl/envs/lunar_lander_test.cpp is empty without)
  target_link_libraries(gbrl_tests PRIVATE gbrl::box2d_envs)
endif()
catch_discover_tests(gbrl_tests)

# Sanitizer suites (.ci/sanitize; docs/reliability.md says why these files): never built by default,
# built in their own folders whose CMAKE_CXX_FLAGS carry -fsanitize=..., so the whole suite, too slow
# under the sanitizers on 2 cores, is not. The address/undefined one covers loading (model files,
# bounds, checkpoints), binning, learners, prediction, SHAP and the C export; the thread one the
# tests that run several threads: fits and predictions at two threads, and concurrent predict().
set(GBRL_SANITIZER_TEST_SOURCES io/model_file_test.cpp io/bounded_loading_test.cpp io/bounded_checkpoint_test.cpp
    data/binning_test.cpp learners/categorical_scan_test.cpp boosting/prediction_test.cpp boosting/bad_input_test.cpp
    explain/tree_shap_test.cpp export/c_export_test.cpp backend/vector_predict_test.cpp)
set(GBRL_THREAD_TEST_SOURCES core/worker_pool_test.cpp boosting/concurrent_predict_test.cpp learners/determinism_test.cpp boosting/prediction_test.cpp
    explain/tree_shap_test.cpp)
foreach(suite IN ITEMS sanitizer thread)
  string(TOUPPER ${suite} upper)
  add_executable(gbrl_${suite}_tests EXCLUDE_FROM_ALL ${GBRL_${upper}_TEST_SOURCES})
  target_include_directories(gbrl_${suite}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(gbrl_${suite}_tests PRIVATE gbrl_test_main gbrl::gbrl gbrl_warnings Catch2::Catch2)
endforeach()

# Reference-data parity tests: hidden Catch cases (catch_discover_tests leaves them out, so a skip is
# never counted as a pass), each run as one CTest entry. The recorded data lies in tests/data (see
# tests/data/README.md); a missing default reference folder (tests/data/<name>, or <name> below
# $GBRL_REFERENCE_DEFAULT_ROOT) makes it return 77, reported as skipped; a missing folder named by its
# variable fails it (tests/rl/envs/reference_data.hpp).
function(gbrl_add_reference_test name tag)
  add_test(NAME ${name} COMMAND gbrl_tests "[${tag}]")
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77 LABELS reference TIMEOUT 600)
endfunction()
gbrl_add_reference_test(rl.envs.gymnasium_parity env_parity)      # GBRL_ENV_REFERENCE_DIR
gbrl_add_reference_test(rl.envs.minigrid_parity minigrid_parity)  # GBRL_MINIGRID_REFERENCE_DIR
if(TARGET gbrl::box2d_envs)
  gbrl_add_reference_test(rl.envs.lunarlander_parity lunar_parity) # GBRL_LUNARLANDER_REFERENCE_DIR
  # Its folder rules, as for the classic-control files below: a missing default skips, a missing named
  # folder fails.
  add_test(NAME rl.envs.lunarlander_parity.missing_default
           COMMAND ${CMAKE_COMMAND} -E env --unset=GBRL_LUNARLANDER_REFERENCE_DIR
                   GBRL_REFERENCE_DEFAULT_ROOT=${CMAKE_CURRENT_BINARY_DIR}/no-reference-data
                   $<TARGET_FILE:gbrl_tests> [lunar_parity])
  set_tests_properties(rl.envs.lunarlander_parity.missing_default PROPERTIES
                       PASS_REGULAR_EXPRESSION "SKIPPED, no reference folder at .*no-reference-data" LABELS reference)
  add_test(NAME rl.envs.lunarlander_parity.missing_named
           COMMAND ${CMAKE_COMMAND} -E env GBRL_LUNARLANDER_REFERENCE_DIR=${CMAKE_CURRENT_BINARY_DIR}/no-reference-data
                   $<TARGET_FILE:gbrl_tests> [lunar_parity])
  set_tests_properties(rl.envs.lunarlander_parity.missing_named PROPERTIES
                       PASS_REGULAR_EXPRESSION "FAILED.*GBRL_LUNARLANDER_REFERENCE_DIR\\)" LABELS reference)
endif()
# The two rules themselves: a missing default folder skips (the message and exit 77, never a pass),
# a missing folder that the variable names fails, naming the variable (Catch wraps long message lines,
# so the pattern spans lines and holds no space).
add_test(NAME rl.envs.reference_rule.missing_default
         COMMAND ${CMAKE_COMMAND} -E env --unset=GBRL_ENV_REFERENCE_DIR
                 GBRL_REFERENCE_DEFAULT_ROOT=${CMAKE_CURRENT_BINARY_DIR}/no-reference-data $<TARGET_FILE:gbrl_tests>
                 [env_parity])
set_tests_properties(rl.envs.reference_rule.missing_default PROPERTIES
                     PASS_REGULAR_EXPRESSION "SKIPPED, no reference folder at .*no-reference-data" LABELS reference)
add_test(NAME rl.envs.reference_rule.missing_named
         COMMAND ${CMAKE_COMMAND} -E env GBRL_ENV_REFERENCE_DIR=${CMAKE_CURRENT_BINARY_DIR}/no-reference-data
                 $<TARGET_FILE:gbrl_tests> [env_parity])
set_tests_properties(rl.envs.reference_rule.missing_named PROPERTIES
                     PASS_REGULAR_EXPRESSION "FAILED.*GBRL_ENV_REFERENCE_DIR\\)" LABELS reference)
# The C export compiled with the system C compiler ($CC, else cc, gcc or clang on PATH) and compared with
# the library: hidden Catch cases in one CTest entry, skipped (77) where no C compiler is found.
add_test(NAME export.c_compiled COMMAND gbrl_tests "[c_compiled]")
set_tests_properties(export.c_compiled PROPERTIES SKIP_RETURN_CODE 77 LABELS export TIMEOUT 600)
# Graphviz's dot renders the drawings of gbrl/export/graphviz.hpp; skipped (77) where dot is missing.
gbrl_add_reference_test(export.graphviz_render dot_render)
# The inventory example of docs/environments.md runs end to end (PPO on mixed observations, checkpoint).
if(TARGET train_inventory)
  add_test(NAME examples.train_inventory COMMAND train_inventory ${CMAKE_CURRENT_BINARY_DIR}/inventory_run)
  set_tests_properties(examples.train_inventory PROPERTIES PASS_REGULAR_EXPRESSION "untrained -?[0-9.]+, trained"
                                                           TIMEOUT 120)
endif()
add_subdirectory(cmake)
add_subdirectory(gbrl_train)
add_subdirectory(gbrl_explain)

# --- CUDA backend ------------------------------------------------------------------------------------
# The cuda backend without gbrl::cuda linked fails to build, saying what to link (needs no CUDA).
add_library(gbrl_failtest_cuda_without_library OBJECT EXCLUDE_FROM_ALL cuda/failtest/cuda_without_library.cpp)
add_library(gbrl_failtest_cuda_without_library_control OBJECT cuda/failtest/cuda_without_library.cpp)
target_compile_definitions(gbrl_failtest_cuda_without_library_control PRIVATE GBRL_FAILTEST_VALID)
foreach(target IN ITEMS gbrl_failtest_cuda_without_library gbrl_failtest_cuda_without_library_control)
  target_link_libraries(${target} PRIVATE gbrl::gbrl gbrl_warnings)
endforeach()
add_test(NAME packaging.failtest.cuda_without_library
         COMMAND "${CMAKE_COMMAND}" "-DBUILD_DIR=${CMAKE_BINARY_DIR}" "-DBUILD_TYPE=$<CONFIG>"
                 "-DCONTROL_TARGET=gbrl_failtest_cuda_without_library_control"
                 "-DTARGET=gbrl_failtest_cuda_without_library"
                 "-DEXPECT_TEXT=target_link_libraries(<target> PRIVATE gbrl::cuda)"
                 -P "${CMAKE_CURRENT_SOURCE_DIR}/cmake/expect_compile_error.cmake")
set_tests_properties(packaging.failtest.cuda_without_library PROPERTIES RESOURCE_LOCK gbrl_build_tree
                                                                        LABELS packaging TIMEOUT 300)

# The GPU tests: built where gbrl::cuda is; skipped (CTest SKIP_RETURN_CODE) where no GPU is present.
if(TARGET gbrl::cuda)
  add_executable(gbrl_cuda_tests cuda/cuda_test_main.cpp cuda/cuda_backend_gpu.cpp)
  target_include_directories(gbrl_cuda_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(gbrl_cuda_tests PRIVATE gbrl::cuda gbrl::gbrl gbrl_warnings Catch2::Catch2)
  add_test(NAME cuda.gpu_tests COMMAND gbrl_cuda_tests)
  set_tests_properties(cuda.gpu_tests PROPERTIES SKIP_RETURN_CODE 77 LABELS cuda TIMEOUT 600)
endif()
