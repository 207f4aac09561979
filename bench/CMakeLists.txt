# Benchmarks. Each one that compares against another library is built only where that library is
# found, so a plain build of gbrl never needs it.

find_library(GBRL_XGBOOST_LIBRARY NAMES xgboost)
find_path(GBRL_XGBOOST_INCLUDE_DIR NAMES xgboost/c_api.h)
if(GBRL_XGBOOST_LIBRARY AND GBRL_XGBOOST_INCLUDE_DIR)
  add_executable(gbrl_bench_xgboost xgboost_comparison.cpp)
  target_include_directories(gbrl_bench_xgboost SYSTEM PRIVATE ${GBRL_XGBOOST_INCLUDE_DIR})
  target_link_libraries(gbrl_bench_xgboost PRIVATE gbrl::gbrl gbrl_warnings ${GBRL_XGBOOST_LIBRARY})
else()
  message(STATUS "gbrl: XGBoost (libxgboost and xgboost/c_api.h) not found; skipping gbrl_bench_xgboost")
endif()
