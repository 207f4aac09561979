// Must not compile: greedy takes a split_criterion, and a criterion whose score returns float and
// which has no parent_term is not one. The test passes only if the error names split_criterion.
// With GBRL_FAILTEST_VALID defined the same file uses l2 and must compile (the control).

#include <gbrl/learners/greedy.hpp>
#include <gbrl/split/l2.hpp>

#include <string_view>

namespace {

struct almost_a_criterion {
    static constexpr std::string_view name = "almost";
    static void prepare(const gbrl::matrix_cref& raw, gbrl::row_matrix& prepared) { prepared = raw; }
    static float score(const double*, const double*, gbrl::index_t) { return 0.0F; }
};

#ifdef GBRL_FAILTEST_VALID
using criterion = gbrl::l2;
#else
using criterion = almost_a_criterion;
#endif

} // namespace

static_assert(gbrl::greedy<criterion>::name == "greedy");
