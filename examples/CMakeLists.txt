add_executable(supervised_regression supervised_regression.cpp)
target_link_libraries(supervised_regression PRIVATE gbrl::gbrl gbrl_warnings)

# An environment of one's own with numeric and categorical columns (docs/environments.md).
add_executable(train_inventory inventory/train_inventory.cpp)
target_link_libraries(train_inventory PRIVATE gbrl::gbrl gbrl_warnings)

# gbrl_train: the per-environment configs are compiled in, so the program needs no files beside it.
find_package(CLI11 2 REQUIRED CONFIG)
file(GLOB GBRL_CONFIG_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/configs/*.json)
set(GBRL_CONFIG_ENTRIES "")
list(LENGTH GBRL_CONFIG_FILES GBRL_CONFIG_COUNT)
foreach(config_file IN LISTS GBRL_CONFIG_FILES)
  get_filename_component(config_name ${config_file} NAME_WE)
  file(READ ${config_file} config_text)
  string(APPEND GBRL_CONFIG_ENTRIES "    {\"${config_name}\", R\"gbrl_config(${config_text})gbrl_config\"},\n")
endforeach()
configure_file(gbrl_train/embedded_configs.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/gbrl_train_generated/embedded_configs.hpp @ONLY)

add_executable(gbrl_train gbrl_train/main.cpp gbrl_train/run_oblivious_cosine.cpp gbrl_train/run_oblivious_l2.cpp
                          gbrl_train/run_greedy_cosine.cpp gbrl_train/run_greedy_l2.cpp)
target_include_directories(gbrl_train PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/gbrl_train_generated)
target_link_libraries(gbrl_train PRIVATE gbrl::gbrl gbrl_warnings CLI11::CLI11)
if(TARGET gbrl::box2d_envs) # LunarLander-v2, LunarLanderContinuous-v2
  target_link_libraries(gbrl_train PRIVATE gbrl::box2d_envs)
endif()
if(TARGET gbrl::cuda) # --device cuda
  target_sources(gbrl_train PRIVATE gbrl_train/run_cuda.cpp)
  target_link_libraries(gbrl_train PRIVATE gbrl::cuda)
  target_compile_definitions(gbrl_train PRIVATE GBRL_TRAIN_WITH_CUDA)
endif()

# `cmake --workflow --preset example` builds and runs the main job through this target: PPO on
# CartPole-v1 with the paper's settings, with live progress.
add_custom_target(run_example COMMAND gbrl_train --env CartPole-v1 --algo ppo --out ${CMAKE_BINARY_DIR}/runs/quickstart
                  DEPENDS gbrl_train USES_TERMINAL
                  COMMENT "Training PPO on CartPole-v1 (paper settings)")
add_custom_target(run_supervised_example COMMAND supervised_regression ${CMAKE_BINARY_DIR}/example_out
                  DEPENDS supervised_regression USES_TERMINAL)

# gbrl_explain: importances, SHAP pictures, tree drawings and the C export of a trained policy
# (docs/explain.md).
add_executable(gbrl_explain gbrl_explain/main.cpp)
target_link_libraries(gbrl_explain PRIVATE gbrl::gbrl gbrl_warnings CLI11::CLI11)
if(TARGET gbrl::box2d_envs)
  target_link_libraries(gbrl_explain PRIVATE gbrl::box2d_envs)
endif()
