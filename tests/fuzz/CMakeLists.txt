# libFuzzer targets for model files and checkpoints (GBRL_BUILD_FUZZERS; docs/reliability.md).
# Each fuzzer is built with libFuzzer, AddressSanitizer (leaks included) and UndefinedBehaviorSanitizer
# trapping on the first report, so a crash, leak, UB or non-library exception stops the run.

set(GBRL_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g -O1)

foreach(kind IN ITEMS json cbor)
  add_executable(gbrl_fuzz_model_${kind} model_file_fuzzer.cpp)
  target_compile_definitions(gbrl_fuzz_model_${kind} PRIVATE GBRL_FUZZ_CBOR=$<STREQUAL:${kind},cbor>)
endforeach()
add_executable(gbrl_fuzz_checkpoint checkpoint_fuzzer.cpp)
set(GBRL_FUZZERS gbrl_fuzz_model_json gbrl_fuzz_model_cbor gbrl_fuzz_checkpoint)
foreach(target IN LISTS GBRL_FUZZERS)
  target_compile_options(${target} PRIVATE ${GBRL_FUZZ_FLAGS})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${target} PRIVATE gbrl::gbrl gbrl_warnings)
endforeach()

# The seed corpus, written at build time from the library's own saves (nothing binary is committed).
add_executable(gbrl_fuzz_make_seeds make_seeds.cpp)
target_link_libraries(gbrl_fuzz_make_seeds PRIVATE gbrl::gbrl gbrl_warnings)
set(GBRL_FUZZ_SEEDS ${CMAKE_CURRENT_BINARY_DIR}/seeds)
add_custom_command(OUTPUT ${GBRL_FUZZ_SEEDS}/stamp
                   COMMAND ${CMAKE_COMMAND} -E rm -rf ${GBRL_FUZZ_SEEDS}
                   COMMAND gbrl_fuzz_make_seeds ${GBRL_FUZZ_SEEDS}
                   COMMAND ${CMAKE_COMMAND} -E touch ${GBRL_FUZZ_SEEDS}/stamp
                   DEPENDS gbrl_fuzz_make_seeds
                   COMMENT "Writing the fuzzers' seed corpus")
add_custom_target(gbrl_fuzz_seeds ALL DEPENDS ${GBRL_FUZZ_SEEDS}/stamp)
