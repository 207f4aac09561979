// Must not compile: ensemble takes a tree_learner, and a criterion passed in its place (a likely
// slip: ensemble<l2> for ensemble<greedy<l2>>) is not one. The test passes only if the error names
// tree_learner. With GBRL_FAILTEST_VALID defined the same file uses greedy<l2> and must compile
// (the control).

#include <gbrl/boosting/ensemble.hpp>
#include <gbrl/learners/greedy.hpp>
#include <gbrl/split/l2.hpp>

#ifdef GBRL_FAILTEST_VALID
using learner = gbrl::greedy<gbrl::l2>;
#else
using learner = gbrl::l2;
#endif

static_assert(sizeof(gbrl::ensemble<learner>) > 0);
