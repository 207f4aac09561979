# Command-line tests of gbrl_train: a short run with resume, and every bad-input path ending in a
# clear one-line error.
if(NOT TARGET gbrl_train)
  return()
endif()

set(work ${CMAKE_CURRENT_BINARY_DIR}/work)
file(MAKE_DIRECTORY ${work})
file(WRITE ${work}/broken.json "{\"n_envs\": 4,")
file(WRITE ${work}/unknown_key.json "{\"env\": \"CartPole-v1\", \"n_envz\": 4}")

add_test(NAME gbrl_train.short_run_and_resume
         COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:gbrl_train> -DWORKDIR=${work}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/train_and_resume.cmake)

# MiniGrid: the categorical observation through gbrl_train, with the paper's presets (a PPO rollout is
# 16 x 256 steps, an A2C one 128 x 10).
add_test(NAME gbrl_train.minigrid_ppo_short_run_and_resume
         COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:gbrl_train> -DWORKDIR=${work} -DENV_ID=MiniGrid-DoorKey-5x5-v0
                 -DALGO=ppo -DSTEPS=4096 -DRUN=minigrid_ppo -P ${CMAKE_CURRENT_SOURCE_DIR}/train_and_resume.cmake)
add_test(NAME gbrl_train.minigrid_a2c_short_run_and_resume
         COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:gbrl_train> -DWORKDIR=${work} -DENV_ID=MiniGrid-Fetch-5x5-N2-v0
                 -DALGO=a2c -DSTEPS=2560 -DRUN=minigrid_a2c -P ${CMAKE_CURRENT_SOURCE_DIR}/train_and_resume.cmake)
# AWR (off-policy): the reference's presets, a training phase every 2000 (MiniGrid 1500) steps after the
# first 1000; the resumed run restores its replay buffer.
add_test(NAME gbrl_train.awr_short_run_and_resume
         COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:gbrl_train> -DWORKDIR=${work} -DENV_ID=CartPole-v1
                 -DALGO=awr -DSTEPS=4000 -DRUN=awr -P ${CMAKE_CURRENT_SOURCE_DIR}/train_and_resume.cmake)
add_test(NAME gbrl_train.minigrid_awr_short_run_and_resume
         COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:gbrl_train> -DWORKDIR=${work} -DENV_ID=MiniGrid-DoorKey-5x5-v0
                 -DALGO=awr -DSTEPS=3000 -DRUN=minigrid_awr -P ${CMAKE_CURRENT_SOURCE_DIR}/train_and_resume.cmake)
set_tests_properties(gbrl_train.minigrid_ppo_short_run_and_resume gbrl_train.minigrid_a2c_short_run_and_resume
                     gbrl_train.awr_short_run_and_resume gbrl_train.minigrid_awr_short_run_and_resume
                     PROPERTIES TIMEOUT 300)

# Checkpoints survive SIGKILL at any moment: 34 runs killed (inside checkpoint writes through the test
# hook, and at random times), resumed, and compared with the uninterrupted run bit for bit.
if(UNIX)
  add_executable(gbrl_crash_consistency crash_consistency.cpp)
  target_link_libraries(gbrl_crash_consistency PRIVATE gbrl::gbrl gbrl_warnings)
  add_test(NAME gbrl_train.crash_consistency
           COMMAND gbrl_crash_consistency $<TARGET_FILE:gbrl_train> ${CMAKE_CURRENT_BINARY_DIR}/crash_work)
  set_tests_properties(gbrl_train.crash_consistency PROPERTIES TIMEOUT 600)
endif()

function(gbrl_train_error_test name args expect)
  add_test(NAME gbrl_train.error.${name}
           COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:gbrl_train> -DWORKDIR=${work} "-DARGS=${args}"
                   "-DEXPECT=${expect}" -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_error.cmake)
endfunction()

gbrl_train_error_test(unknown_environment "--env Foo-v0" "unknown environment \"Foo-v0\"; known: CartPole-v1")
gbrl_train_error_test(unknown_minigrid_task "--env MiniGrid-DoorKey-7x7-v0" "MiniGrid-DoorKey-5x5-v0")
gbrl_train_error_test(unknown_algorithm "--algo dqn" "no built-in config for algorithm \"dqn\"")
gbrl_train_error_test(setting_of_wrong_type "--set n_envs=abc" "bad setting")
gbrl_train_error_test(unknown_setting "--set nope=1" "unknown setting \"nope\"")
gbrl_train_error_test(setting_out_of_range "--set gamma=2" "gamma must be in")
gbrl_train_error_test(bad_learner "--set learner=xgb" "learner must be oblivious or greedy")
gbrl_train_error_test(malformed_override "--set gamma" "--set expects key=value")
gbrl_train_error_test(missing_config "--config no_such_file.json" "cannot read config file no_such_file.json")
gbrl_train_error_test(broken_config "--config broken.json" "is not valid JSON")
gbrl_train_error_test(config_with_unknown_key "--config unknown_key.json" "unknown setting \"n_envz\"")
# With every GPU hidden, --device cuda must say it is not available, with or without the CUDA backend.
gbrl_train_error_test(unavailable_device "--device cuda" "--device cuda is not available")
set_tests_properties(gbrl_train.error.unavailable_device PROPERTIES ENVIRONMENT "CUDA_VISIBLE_DEVICES=-1")
gbrl_train_error_test(unknown_device "--device tpu" "--device must be cpu or cuda, got tpu")
gbrl_train_error_test(zero_steps "--steps 0" "--steps must be positive, got 0")
gbrl_train_error_test(negative_seed "--seed -5" "--seed must be a non-negative integer, got -5")
gbrl_train_error_test(huge_n_envs "--set n_envs=1000000000" "setting n_envs must be at most 65536")
gbrl_train_error_test(huge_rollout "--set n_envs=65536 --set n_steps=1024" "n_envs x n_steps")
gbrl_train_error_test(huge_n_threads "--set n_threads=100000" "setting n_threads must be in")
gbrl_train_error_test(resume_without_folder "--resume" "--resume needs --out")
gbrl_train_error_test(resume_without_checkpoint "--resume --out no_such_run" "cannot read config file")
gbrl_train_error_test(resume_with_other_settings "--resume --out run --env Acrobot-v1" "only --steps")
gbrl_train_error_test(negative_steps "--steps=-5" "--steps must be positive")
gbrl_train_error_test(negative_eval_episodes "--eval-episodes=-1" "--eval-episodes must be >= 0")
gbrl_train_error_test(unknown_flag "--bogus" "bogus")
set_tests_properties(gbrl_train.short_run_and_resume PROPERTIES TIMEOUT 120)

# The lunar lander (Box2D) through gbrl_train with the paper's A2C preset (32 x 5 steps a rollout),
# checkpointed and resumed; where Box2D is not built, asking for it is a clear error.
if(TARGET gbrl::box2d_envs)
  add_test(NAME gbrl_train.lunarlander_a2c_short_run_and_resume
           COMMAND ${CMAKE_COMMAND} -DPROGRAM=$<TARGET_FILE:gbrl_train> -DWORKDIR=${work} -DENV_ID=LunarLander-v2
                   -DALGO=a2c -DSTEPS=3200 -DRUN=lunarlander_a2c -P ${CMAKE_CURRENT_SOURCE_DIR}/train_and_resume.cmake)
  set_tests_properties(gbrl_train.lunarlander_a2c_short_run_and_resume PROPERTIES TIMEOUT 300)
else()
  gbrl_train_error_test(lunarlander_without_box2d "--env LunarLander-v2" "built without Box2D")
endif()
