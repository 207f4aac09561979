#pragma once
// Instruction sets for the SHAP walks. The library's interface needs no -march flag: the lane loops
// (shap_path.hpp) are compiled for the baseline (SSE2 on x86-64) and, through function attributes,
// for AVX2 and AVX-512, and the widest the processor has is chosen at run time (as the CPU backend's
// predictor does). The helpers are
// forced inline so that they take the instruction set of the function they are inlined into.

#if defined(__GNUC__)
#define GBRL_SHAP_INLINE __attribute__((always_inline)) inline
#else
#define GBRL_SHAP_INLINE inline
#endif

// Defining GBRL_SHAP_HAS_TARGETS as 0 before including gbrl keeps the baseline variant alone.
#if !defined(GBRL_SHAP_HAS_TARGETS) && defined(__x86_64__) && defined(__GNUC__)
#define GBRL_SHAP_HAS_TARGETS 1
#elif !defined(GBRL_SHAP_HAS_TARGETS)
#define GBRL_SHAP_HAS_TARGETS 0
#endif
#if GBRL_SHAP_HAS_TARGETS
#define GBRL_SHAP_TARGET_AVX2 __attribute__((target("avx2")))
#define GBRL_SHAP_TARGET_AVX512 __attribute__((target("avx512f")))
#endif

namespace gbrl::detail {

/// The instruction sets the SHAP walks are compiled for.
enum class shap_isa { baseline, avx2, avx512 };

/// The widest one this process may run.
inline shap_isa shap_isa_available() {
#if GBRL_SHAP_HAS_TARGETS
    // __builtin_cpu_init first: this may run during static initialisation, before GCC's own.
    static const shap_isa best = [] {
        __builtin_cpu_init();
        if (__builtin_cpu_supports("avx512f")) return shap_isa::avx512;
        if (__builtin_cpu_supports("avx2")) return shap_isa::avx2;
        return shap_isa::baseline;
    }();
    return best;
#else
    return shap_isa::baseline;
#endif
}

} // namespace gbrl::detail
