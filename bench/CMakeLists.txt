# Benchmarks. gbrl_bench is always built; its XGBoost figures, and the XGBoost comparison program,
# only where XGBoost is found, so a plain build of gbrl never needs it.

find_package(CLI11 2 REQUIRED CONFIG)
find_library(GBRL_XGBOOST_LIBRARY NAMES xgboost)
find_path(GBRL_XGBOOST_INCLUDE_DIR NAMES xgboost/c_api.h)
if(GBRL_XGBOOST_LIBRARY AND GBRL_XGBOOST_INCLUDE_DIR)
  set(GBRL_BENCH_XGBOOST ON)
else()
  set(GBRL_BENCH_XGBOOST OFF)
  message(STATUS "gbrl: XGBoost (libxgboost and xgboost/c_api.h) not found; gbrl_bench runs without its XGBoost "
                 "figures and gbrl_bench_xgboost is skipped")
endif()

add_executable(gbrl_bench gbrl_bench.cpp)
target_link_libraries(gbrl_bench PRIVATE gbrl::gbrl gbrl_warnings CLI11::CLI11)
# The results name the commit they were measured on, wherever the program is run from.
target_compile_definitions(gbrl_bench PRIVATE GBRL_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
if(GBRL_BENCH_XGBOOST)
  target_compile_definitions(gbrl_bench PRIVATE GBRL_BENCH_WITH_XGBOOST)
  target_include_directories(gbrl_bench SYSTEM PRIVATE ${GBRL_XGBOOST_INCLUDE_DIR})
  target_link_libraries(gbrl_bench PRIVATE ${GBRL_XGBOOST_LIBRARY})

  add_executable(gbrl_bench_xgboost xgboost_comparison.cpp)
  target_include_directories(gbrl_bench_xgboost SYSTEM PRIVATE ${GBRL_XGBOOST_INCLUDE_DIR})
  target_link_libraries(gbrl_bench_xgboost PRIVATE gbrl::gbrl gbrl_warnings ${GBRL_XGBOOST_LIBRARY})
endif()

# One-row prediction: the tree-lane predictor against the block predictor (docs/benchmarks.md).
add_executable(gbrl_bench_one_row one_row_predict.cpp)
target_link_libraries(gbrl_bench_one_row PRIVATE gbrl::gbrl gbrl_warnings)

# The CUDA backend against the CPU backend, where gbrl::cuda is built.
if(TARGET gbrl::cuda)
  add_executable(gbrl_bench_cuda gbrl_bench_cuda.cpp)
  target_link_libraries(gbrl_bench_cuda PRIVATE gbrl::cuda gbrl::gbrl gbrl_warnings CLI11::CLI11)
  # The card's atomic-add rates by type, in the level histograms' shape (docs/cuda.md).
  add_executable(gbrl_bench_atomics gbrl_bench_atomics.cu)
  set_target_properties(gbrl_bench_atomics PROPERTIES CUDA_STANDARD 17 CUDA_STANDARD_REQUIRED ON)
  target_link_libraries(gbrl_bench_atomics PRIVATE CUDA::cudart)
endif()

# The standalone C export of a CartPole policy against the library's predict (docs/export.md). It
# compiles the export with the system C compiler at run time (--cc), so CMake needs no C language.
add_executable(gbrl_bench_c_export c_export_bench.cpp)
target_link_libraries(gbrl_bench_c_export PRIVATE gbrl::gbrl gbrl_warnings CLI11::CLI11 ${CMAKE_DL_LIBS})
target_compile_definitions(gbrl_bench_c_export PRIVATE GBRL_BENCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Threads on a busy machine: fit, predict and PPO with 1 and 2 threads, idle and
# beside a load generator the program starts and stops itself (docs/benchmarks.md).
if(UNIX)
  add_executable(gbrl_bench_under_load under_load.cpp)
  target_link_libraries(gbrl_bench_under_load PRIVATE gbrl::gbrl gbrl_warnings)
endif()
