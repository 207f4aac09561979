cmake_minimum_required(VERSION 3.25)
project(gbrl VERSION 0.1.0 LANGUAGES CXX DESCRIPTION "Gradient Boosting Reinforcement Learning: header-only C++20")

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(GBRL_BUILD_TESTS "Build gbrl's tests" ${PROJECT_IS_TOP_LEVEL})
option(GBRL_BUILD_EXAMPLES "Build gbrl's examples" ${PROJECT_IS_TOP_LEVEL})
option(GBRL_BUILD_BENCHMARKS "Build gbrl's benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(GBRL_INSTALL "Generate gbrl's install rules" ${PROJECT_IS_TOP_LEVEL})
option(GBRL_BUILD_FUZZERS "Build gbrl's libFuzzer targets (Clang with -fsanitize=fuzzer only)" OFF)
option(GBRL_ENABLE_OPENMP "Use OpenMP threads where OpenMP is found" ON)
# Off where gbrl is a subproject: a consumer's configure should not look for, and compile with, nvcc
# unless it asks for the cuda backend.
option(GBRL_ENABLE_CUDA "Build the CUDA backend library gbrl::cuda where a CUDA compiler is found"
       ${PROJECT_IS_TOP_LEVEL})

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.11 REQUIRED)

add_library(gbrl INTERFACE)
add_library(gbrl::gbrl ALIAS gbrl)
target_compile_features(gbrl INTERFACE cxx_std_20)
target_include_directories(gbrl INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(gbrl INTERFACE Eigen3::Eigen nlohmann_json::nlohmann_json)
# No fused multiply-adds in anything compiled against gbrl: a consumer building with -march=haswell
# (or any FMA target) would otherwise let the compiler fuse a * b + c in the split scores, leaf means
# and predictions, and its trees would differ from the GPU's (built with --fmad=false) and from a
# build for another processor. Intrinsics that ask for an FMA still get one.
target_compile_options(gbrl INTERFACE $<$<AND:$<COMPILE_LANGUAGE:CXX>,$<CXX_COMPILER_ID:GNU,Clang,AppleClang>>:-ffp-contract=off>)

set(GBRL_USES_OPENMP OFF)
if(GBRL_ENABLE_OPENMP)
  find_package(OpenMP COMPONENTS CXX)
  if(OpenMP_CXX_FOUND)
    set(GBRL_USES_OPENMP ON)
    target_link_libraries(gbrl INTERFACE OpenMP::OpenMP_CXX)
  else()
    message(STATUS "gbrl: OpenMP not found; building serial")
  endif()
endif()

# --- CUDA: the optional static library gbrl::cuda (cuda/*.cu) ------------------------------------------
# Built where GBRL_ENABLE_CUDA is ON and check_language finds a CUDA compiler; the headers compile
# without it. Users of the cuda backend link gbrl::cuda, which carries GBRL_HAS_CUDA_LIBRARY.
set(GBRL_HAS_CUDA OFF)
if(GBRL_ENABLE_CUDA)
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 90) # Hopper; override with -DCMAKE_CUDA_ARCHITECTURES=...
    endif()
    enable_language(CUDA)
    find_package(CUDAToolkit REQUIRED)
    set(GBRL_HAS_CUDA ON)
    file(GLOB GBRL_CUDA_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cuda/*.cu)
    add_library(gbrl_cuda STATIC ${GBRL_CUDA_SOURCES})
    add_library(gbrl::cuda ALIAS gbrl_cuda)
    set_target_properties(gbrl_cuda PROPERTIES EXPORT_NAME cuda
                                               POSITION_INDEPENDENT_CODE ON)
    target_link_libraries(gbrl_cuda PUBLIC gbrl CUDA::cudart)
    target_compile_definitions(gbrl_cuda PUBLIC GBRL_HAS_CUDA_LIBRARY)
    # --fmad=false: the split scores round each product and sum as the CPU's do (nvcc fuses them by
    # default), so equal histograms give equal scores and the same splits.
    target_compile_options(gbrl_cuda PRIVATE $<$<COMPILE_LANGUAGE:CUDA>:-std=c++20 --expt-relaxed-constexpr --fmad=false>)
    message(STATUS "gbrl: building gbrl::cuda with ${CMAKE_CUDA_COMPILER} for CUDA architectures "
                   "${CMAKE_CUDA_ARCHITECTURES}")
  else()
    message(STATUS "gbrl: no CUDA compiler found; gbrl::cuda is not built (the headers still work)")
  endif()
endif()

# --- Box2D: the lunar landers, through the INTERFACE target gbrl::box2d_envs --------------------------
# LunarLander-v2 and LunarLanderContinuous-v2 need Box2D 2.4 (Debian: libbox2d-dev). Where it is found,
# gbrl::box2d_envs links it and defines GBRL_HAS_BOX2D, which registers both ids; elsewhere they are
# not built, and asking for one says so. The core library stays header-only and needs no Box2D.
option(GBRL_ENABLE_BOX2D "Build the Box2D environments (LunarLander) where Box2D 2.4 is found" ON)
set(GBRL_HAS_BOX2D OFF)
if(GBRL_ENABLE_BOX2D)
  find_package(box2d 2.4 CONFIG QUIET)
  if(box2d_FOUND)
    set(GBRL_HAS_BOX2D ON)
    add_library(gbrl_box2d_envs INTERFACE)
    add_library(gbrl::box2d_envs ALIAS gbrl_box2d_envs)
    set_target_properties(gbrl_box2d_envs PROPERTIES EXPORT_NAME box2d_envs)
    target_link_libraries(gbrl_box2d_envs INTERFACE gbrl box2d::box2d)
    target_compile_definitions(gbrl_box2d_envs INTERFACE GBRL_HAS_BOX2D)
    message(STATUS "gbrl: Box2D ${box2d_VERSION} found; LunarLander-v2 and LunarLanderContinuous-v2 are built "
                   "(gbrl::box2d_envs)")
  else()
    message(STATUS "gbrl: Box2D 2.4 not found (Debian: libbox2d-dev); LunarLander-v2 and "
                   "LunarLanderContinuous-v2 are not built")
  endif()
else()
  message(STATUS "gbrl: GBRL_ENABLE_BOX2D is OFF; LunarLander-v2 and LunarLanderContinuous-v2 are not built")
endif()

# Warnings for gbrl's own programs only; consumers never inherit them.
add_library(gbrl_warnings INTERFACE)
target_compile_options(gbrl_warnings INTERFACE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow>)

# Examples first: the tests drive gbrl_train's command line.
if(GBRL_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(GBRL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GBRL_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
# The fuzzers need Clang's libFuzzer; elsewhere the option only says why nothing was built.
if(GBRL_BUILD_FUZZERS)
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_FLAGS -fsanitize=fuzzer)
  check_cxx_source_compiles([=[
    #include <cstddef>
    #include <cstdint>
    extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }]=] GBRL_HAS_LIBFUZZER)
  unset(CMAKE_REQUIRED_FLAGS)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang" AND GBRL_HAS_LIBFUZZER)
    add_subdirectory(tests/fuzz)
  else()
    message(WARNING "gbrl: GBRL_BUILD_FUZZERS needs Clang with -fsanitize=fuzzer (libclang-rt-<version>-dev); "
                    "the fuzzers are not built")
  endif()
endif()

if(GBRL_INSTALL)
  install(TARGETS gbrl EXPORT gbrlTargets)
  if(GBRL_HAS_CUDA)
    install(TARGETS gbrl_cuda EXPORT gbrlTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  endif()
  if(GBRL_HAS_BOX2D)
    install(TARGETS gbrl_box2d_envs EXPORT gbrlTargets)
  endif()
  install(DIRECTORY include/gbrl DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  set(GBRL_CMAKE_DIR ${CMAKE_INSTALL_DATADIR}/cmake/gbrl)
  install(EXPORT gbrlTargets NAMESPACE gbrl:: DESTINATION ${GBRL_CMAKE_DIR})
  configure_package_config_file(cmake/gbrlConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/gbrlConfig.cmake
                                INSTALL_DESTINATION ${GBRL_CMAKE_DIR})
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/gbrlConfigVersion.cmake COMPATIBILITY SameMinorVersion
                                   ARCH_INDEPENDENT)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/gbrlConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/gbrlConfigVersion.cmake
          DESTINATION ${GBRL_CMAKE_DIR})
endif()
