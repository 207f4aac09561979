#pragma once
// Adam (Kingma and Ba, 2015) for the few parameters that are not trees: the Gaussian policy's
// state-independent log standard deviation.

#include <cmath>
#include <nlohmann/json.hpp>
#include <vector>

namespace gbrl::rl {

struct adam_state {
    std::vector<double> first_moment;
    std::vector<double> second_moment;
    long long steps = 0;
    NLOHMANN_DEFINE_TYPE_INTRUSIVE(adam_state, first_moment, second_moment, steps)
};

struct adam {
    double beta1 = 0.9;
    double beta2 = 0.999;
    double epsilon = 1e-8;

    /// One descent step of params along gradient with learning rate lr.
    void step(std::vector<double>& params, const std::vector<double>& gradient, double lr, adam_state& state) const {
        if (state.first_moment.size() != params.size()) {
            state.first_moment.assign(params.size(), 0.0);
            state.second_moment.assign(params.size(), 0.0);
        }
        ++state.steps;
        const double correction1 = 1 - std::pow(beta1, static_cast<double>(state.steps));
        const double correction2 = 1 - std::pow(beta2, static_cast<double>(state.steps));
        for (std::size_t k = 0; k < params.size(); ++k) {
            state.first_moment[k] = beta1 * state.first_moment[k] + (1 - beta1) * gradient[k];
            state.second_moment[k] = beta2 * state.second_moment[k] + (1 - beta2) * gradient[k] * gradient[k];
            const double m = state.first_moment[k] / correction1;
            const double v = state.second_moment[k] / correction2;
            params[k] -= lr * m / (std::sqrt(v) + epsilon);
        }
    }
};

} // namespace gbrl::rl
