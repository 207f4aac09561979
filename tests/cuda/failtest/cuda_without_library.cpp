// Must not compile: an ensemble on the cuda backend in a target that does not link gbrl::cuda. The
// test passes only if the error says what to link. With GBRL_FAILTEST_VALID defined the same file
// uses the cpu backend and must compile (the control).

#include <gbrl/backend/cuda.hpp>
#include <gbrl/boosting/ensemble.hpp>
#include <gbrl/learners/oblivious.hpp>
#include <gbrl/split/cosine.hpp>

#ifdef GBRL_FAILTEST_VALID
using chosen_backend = gbrl::cpu;
#else
using chosen_backend = gbrl::cuda;
#endif

static_assert(
    sizeof(gbrl::ensemble<gbrl::oblivious<gbrl::cosine>, gbrl::quantile, gbrl::mean_gradient, chosen_backend>) > 0);
