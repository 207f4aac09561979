// One learner and criterion of gbrl_train, in its own translation unit so builds run in parallel.
#include "training_run.hpp"

namespace gbrl_train {

int run_greedy_cosine(const gbrl::rl::on_policy_config& config, const run_options& options) {
    return run_with<gbrl::ensemble<gbrl::greedy<gbrl::cosine>>>(config, options);
}

} // namespace gbrl_train
