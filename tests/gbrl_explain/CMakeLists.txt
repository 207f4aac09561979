# Command-line tests of gbrl_explain: a short CartPole and MiniGrid run explained end to end, and the
# bad-input paths ending in a clear one-line error.
if(NOT TARGET gbrl_explain OR NOT TARGET gbrl_train)
  return()
endif()

set(work ${CMAKE_CURRENT_BINARY_DIR}/work)
file(MAKE_DIRECTORY ${work})

foreach(env IN ITEMS CartPole-v1 MiniGrid-DoorKey-5x5-v0)
  add_test(NAME gbrl_explain.explains_${env}
           COMMAND ${CMAKE_COMMAND} -DTRAIN=$<TARGET_FILE:gbrl_train> -DEXPLAIN=$<TARGET_FILE:gbrl_explain>
                   -DWORKDIR=${work} -DENV_ID=${env} -P ${CMAKE_CURRENT_SOURCE_DIR}/explain_run.cmake)
  set_tests_properties(gbrl_explain.explains_${env} PROPERTIES TIMEOUT 300 FIXTURES_SETUP explained_${env})
endforeach()

function(gbrl_explain_error_test name args expect)
  add_test(NAME gbrl_explain.error.${name}
           COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:gbrl_explain> -DWORKDIR=${work} "-DARGS=${args}"
                   "-DEXPECT=${expect}" -P ${CMAKE_SOURCE_DIR}/tests/gbrl_train/expect_error.cmake)
endfunction()
gbrl_explain_error_test(nothing_to_explain "" "give a run folder or --model FILE --env ID")
gbrl_explain_error_test(model_without_env "--model model.cbor" "--model needs --env")
gbrl_explain_error_test(missing_run_folder "no_such_run" "cannot read no_such_run/config.json")
gbrl_explain_error_test(missing_model_file "--model no_such.cbor --env CartPole-v1" "cannot open model file no_such.cbor")
gbrl_explain_error_test(bad_shap_method "run-CartPole-v1 --shap exact" "--shap must be auto, path or interventional")
gbrl_explain_error_test(bad_sample_count "run-CartPole-v1 --samples 0" "--samples must be positive")
gbrl_explain_error_test(wrong_environment "--model run-CartPole-v1/checkpoint --env Acrobot-v1"
                        "model.cbor has 3 outputs, but Acrobot-v1 with a shared actor-critic needs 4")
set_tests_properties(gbrl_explain.error.bad_shap_method gbrl_explain.error.bad_sample_count
                     gbrl_explain.error.wrong_environment PROPERTIES FIXTURES_REQUIRED explained_CartPole-v1)
