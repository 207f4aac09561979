// gbrl_train's learners on the cuda backend (--device cuda), built only where gbrl::cuda is.
#include "training_run.hpp"

#include <gbrl/backend/cuda.hpp>

namespace gbrl_train {

template <class Learner> using cuda_ensemble = gbrl::ensemble<Learner, gbrl::quantile, gbrl::mean_gradient, gbrl::cuda>;

int run_oblivious_cosine_cuda(const gbrl::rl::on_policy_config& config, const run_options& options) {
    return run_with<cuda_ensemble<gbrl::oblivious<gbrl::cosine>>>(config, options);
}
int run_oblivious_l2_cuda(const gbrl::rl::on_policy_config& config, const run_options& options) {
    return run_with<cuda_ensemble<gbrl::oblivious<gbrl::l2>>>(config, options);
}
int run_greedy_cosine_cuda(const gbrl::rl::on_policy_config& config, const run_options& options) {
    return run_with<cuda_ensemble<gbrl::greedy<gbrl::cosine>>>(config, options);
}
int run_greedy_l2_cuda(const gbrl::rl::on_policy_config& config, const run_options& options) {
    return run_with<cuda_ensemble<gbrl::greedy<gbrl::l2>>>(config, options);
}

} // namespace gbrl_train
