// Actor-critic losses: the per-sample gradients of compute_loss_gradients against central finite
// differences of the per-sample loss and of the mean minibatch loss, the Gaussian log_std gradient,
// the statistics against direct formulas, and PPO's exact zero where the clipped term is the minimum.
//
// Finite differences are taken the way distributions_test.cpp takes them: policy outputs and values
// are floats on a 2^-10 grid in [-4, 4] and the step is 2^-16, so each perturbation is exact and the
// loss is evaluated in double at exactly the intended point. Samples keep their ratios at least 0.05
// from 1 +- clip_range and their values at least 0.01 from the value-clipping kinks, while a step moves
// a ratio by at most about 1e-4, so no difference straddles a kink. The gradients come back as floats,
// rounded to nearest (relative error at most 2^-24 = 6e-8); the differences err by h^2 / 6 |f'''| +
// 1e-16 |f| / h, below 1e-8 here (measured: 1.3e-10 beyond the float rounding). The tolerance
// 1e-7 (1 + |g|) is above 6e-8 |g| + 1e-8 (1 + |g|).

#include <catch2/catch.hpp>
#include <gbrl/core/rng.hpp>
#include <gbrl/rl/distributions/categorical.hpp>
#include <gbrl/rl/distributions/diag_gaussian.hpp>
#include <gbrl/rl/losses/a2c.hpp>
#include <gbrl/rl/losses/actor_critic_loss.hpp>
#include <gbrl/rl/losses/awr.hpp>
#include <gbrl/rl/losses/loss_batch.hpp>
#include <gbrl/rl/losses/ppo.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "support/test_support.hpp"

namespace {

using gbrl::index_t;
using gbrl_test::fd_close;
using gbrl_test::k_fd_step;
using gbrl_test::on_grid;

constexpr double k_vf_coef = 0.871923;
constexpr double k_clip = 0.2;
constexpr int k_batch = 48;

double uniform(gbrl::rng& random, double lo, double hi) { return lo + (hi - lo) * random.uniform(); }

/// A minibatch with its own storage; view() is what the loss reads.
struct minibatch {
    gbrl::row_matrix params;
    std::vector<float> values;
    gbrl::row_matrix actions;
    std::vector<double> old_log_probs;
    std::vector<double> old_values;
    std::vector<double> advantages;
    std::vector<double> returns;

    [[nodiscard]] gbrl::rl::loss_batch view() const {
        return {params, values, actions, old_log_probs, old_values, advantages, returns};
    }
};

/// Sample i's ratio lies in [0.55, 0.75], [0.85, 1.15] or [1.25, 1.6] by i % 3, its advantage is
/// positive or negative by (i / 3) % 2, and V - V_old is inside or outside +-0.2 by (i / 6) % 2, so a
/// batch of 48 holds every combination several times; returns put V on either side of the clipped
/// value. Nothing lies within 0.05 (ratios) or 0.01 (values) of a kink.
template <class Dist> minibatch make_minibatch(const Dist& dist, gbrl::rng& random) {
    const int n_params = dist.n_params();
    minibatch b{
        gbrl::row_matrix(k_batch, n_params), std::vector<float>(k_batch),  gbrl::row_matrix(k_batch, dist.action_dim()),
        std::vector<double>(k_batch),        std::vector<double>(k_batch), std::vector<double>(k_batch),
        std::vector<double>(k_batch)};
    for (index_t i = 0; i < k_batch; ++i) {
        const auto s = static_cast<std::size_t>(i);
        for (int k = 0; k < n_params; ++k) b.params(i, k) = on_grid(random, -2, 2);
        if constexpr (std::is_same_v<Dist, gbrl::rl::categorical>) {
            b.actions(i, 0) = static_cast<float>(random.below(static_cast<std::uint64_t>(n_params)));
        } else {
            for (int k = 0; k < n_params; ++k) {
                const double sigma = std::exp(dist.log_std()[static_cast<std::size_t>(k)]);
                b.actions(i, k) = b.params(i, k) + on_grid(random, -2 * sigma, 2 * sigma);
            }
        }
        static constexpr double ratio_lo[] = {0.55, 0.85, 1.25};
        static constexpr double ratio_hi[] = {0.75, 1.15, 1.6};
        const double ratio = uniform(random, ratio_lo[i % 3], ratio_hi[i % 3]);
        b.old_log_probs[s] = dist.log_prob(b.params.row(i).data(), b.actions.row(i).data()) - std::log(ratio);
        b.advantages[s] = ((i / 3) % 2 == 0 ? 1 : -1) * uniform(random, 0.2, 2.0);

        const bool change_inside = (i / 6) % 2 == 0;
        for (;;) {
            const float value = on_grid(random, -2, 2);
            const double change = (random.uniform() < 0.5 ? -1 : 1) *
                                  (change_inside ? uniform(random, 0.02, 0.18) : uniform(random, 0.22, 0.6));
            const double old_value = value - change;
            const double target = value + uniform(random, -1.5, 1.5);
            const double clipped_value = old_value + std::clamp(change, -k_clip, k_clip);
            if (std::abs(std::abs(value - target) - std::abs(clipped_value - target)) < 0.01 && !change_inside)
                continue; // too near the max's kink
            b.values[s] = value;
            b.old_values[s] = old_value;
            b.returns[s] = target;
            break;
        }
    }
    return b;
}

/// Sample i's term of the loss: policy term + vf_coef * value term - ent_coef * entropy.
template <class Loss, class Dist>
double sample_loss(const Loss& loss, const Dist& dist, const minibatch& b, index_t i, const float* params,
                   double value) {
    const auto s = static_cast<std::size_t>(i);
    const double log_prob = dist.log_prob(params, b.actions.row(i).data());
    return loss.policy_term(log_prob, b.old_log_probs[s], b.advantages[s]).value.loss +
           loss.vf_coef * loss.value_term(value, b.old_values[s], b.returns[s]).loss -
           loss.ent_coef * dist.entropy(params);
}

template <class Loss, class Dist> double mean_loss(const Loss& loss, const Dist& dist, const minibatch& b) {
    double total = 0;
    for (index_t i = 0; i < k_batch; ++i)
        total += sample_loss(loss, dist, b, i, b.params.row(i).data(), b.values[static_cast<std::size_t>(i)]);
    return total / k_batch;
}

/// Perturbs b.params(i, k) (or b.values[i] when k < 0) by +-h, exactly, and returns (f(+) - f(-)) / 2h.
template <class F> double central_difference(minibatch& b, index_t i, int k, F&& f) {
    float& x = k < 0 ? b.values[static_cast<std::size_t>(i)] : b.params(i, k);
    const float original = x;
    x = original + k_fd_step;
    REQUIRE(static_cast<double>(x) - original == static_cast<double>(k_fd_step));
    const double up = f();
    x = original - k_fd_step;
    REQUIRE(original - static_cast<double>(x) == static_cast<double>(k_fd_step));
    const double down = f();
    x = original;
    return (up - down) / (2.0 * static_cast<double>(k_fd_step));
}

/// The losses under test: PPO with and without value clipping, A2C, each with ent_coef 0 and 0.01.
std::vector<gbrl::rl::ppo> ppo_losses() {
    std::vector<gbrl::rl::ppo> out;
    for (const double clip_vf : {0.0, k_clip})
        for (const double ent : {0.0, 0.01}) out.push_back({k_clip, clip_vf, ent, k_vf_coef});
    return out;
}
std::vector<gbrl::rl::a2c> a2c_losses() { return {{0.0, k_vf_coef}, {0.01, k_vf_coef}}; }
/// AWR with a beta and bound that leave some weights below the bound and clip others.
std::vector<gbrl::rl::awr> awr_losses() { return {{0.5, 3.0, 0.0, 0.56}, {0.05, 20.0, 0.01, 0.56}}; }

/// The distributions under test: categorical over 3 actions and a 2-D Gaussian with unequal log stds.
gbrl::rl::categorical categorical_3() { return gbrl::rl::categorical(3); }
gbrl::rl::diag_gaussian gaussian_2() {
    gbrl::rl::diag_gaussian dist(2, -0.5);
    dist.log_std()[1] = 0.3;
    return dist;
}

template <class Loss> std::string describe(const Loss& loss) {
    std::string out = std::string(Loss::name) + " ent_coef " + std::to_string(loss.ent_coef);
    if constexpr (std::is_same_v<Loss, gbrl::rl::ppo>) out += " clip_range_vf " + std::to_string(loss.clip_range_vf);
    return out;
}

template <class Loss, class Dist>
void check_per_sample_gradients(const Loss& loss, const Dist& dist, gbrl::rng& random) {
    minibatch b = make_minibatch(dist, random);
    const gbrl::rl::loss_gradients g = gbrl::rl::compute_loss_gradients(loss, dist, b.view());
    REQUIRE(g.policy.rows() == k_batch);
    REQUIRE(g.policy.cols() == dist.n_params());
    REQUIRE(g.value.size() == static_cast<std::size_t>(k_batch));
    for (index_t i = 0; i < k_batch; ++i) {
        INFO(describe(loss) << ", " << Dist::name << ", sample " << i);
        for (int k = -1; k < dist.n_params(); ++k) {
            const double fd = central_difference(b, i, k, [&] {
                return sample_loss(loss, dist, b, i, b.params.row(i).data(), b.values[static_cast<std::size_t>(i)]);
            });
            const double analytic = k < 0 ? g.value[static_cast<std::size_t>(i)] : g.policy(i, k);
            INFO("output " << k << " (-1: value): analytic " << analytic << ", finite difference " << fd);
            CHECK(fd_close(analytic, fd));
        }
    }
}

template <class Loss, class Dist> void check_mean_gradients(const Loss& loss, const Dist& dist, gbrl::rng& random) {
    minibatch b = make_minibatch(dist, random);
    const gbrl::rl::loss_gradients g = gbrl::rl::compute_loss_gradients(loss, dist, b.view());
    for (index_t i = 0; i < k_batch; ++i) {
        INFO(describe(loss) << ", " << Dist::name << ", sample " << i);
        for (int k = -1; k < dist.n_params(); ++k) {
            const double fd = k_batch * central_difference(b, i, k, [&] { return mean_loss(loss, dist, b); });
            const double analytic = k < 0 ? g.value[static_cast<std::size_t>(i)] : g.policy(i, k);
            INFO("output " << k << " (-1: value): analytic " << analytic << ", B x finite difference " << fd);
            CHECK(fd_close(analytic, fd));
        }
    }
}

template <class Loss> void check_log_std_gradient(const Loss& loss, gbrl::rng& random) {
    const gbrl::rl::diag_gaussian dist = gaussian_2();
    const minibatch b = make_minibatch(dist, random);
    const gbrl::rl::loss_gradients g = gbrl::rl::compute_loss_gradients(loss, dist, b.view());
    REQUIRE(g.distribution_parameters.size() == 2);
    for (std::size_t k = 0; k < 2; ++k) {
        gbrl::rl::diag_gaussian up = dist;
        gbrl::rl::diag_gaussian down = dist;
        up.log_std()[k] += k_fd_step;
        down.log_std()[k] -= k_fd_step;
        const double fd = (mean_loss(loss, up, b) - mean_loss(loss, down, b)) / (up.log_std()[k] - down.log_std()[k]);
        INFO(describe(loss) << ", log_std " << k << ": analytic " << g.distribution_parameters[k]
                            << ", finite difference " << fd);
        CHECK(fd_close(g.distribution_parameters[k], fd));
    }
}

/// The statistics written out from the formulas, without the loss policy's terms.
template <class Loss, class Dist> void check_statistics(const Loss& loss, const Dist& dist, gbrl::rng& random) {
    constexpr bool k_ppo = std::is_same_v<Loss, gbrl::rl::ppo>;
    const minibatch b = make_minibatch(dist, random);
    const gbrl::rl::loss_statistics stats = gbrl::rl::compute_loss_gradients(loss, dist, b.view()).statistics;
    double policy_loss = 0;
    double value_loss = 0;
    double entropy_loss = 0;
    double approx_kl = 0;
    double clipped = 0;
    for (index_t i = 0; i < k_batch; ++i) {
        const auto s = static_cast<std::size_t>(i);
        const double log_prob = dist.log_prob(b.params.row(i).data(), b.actions.row(i).data());
        const double ratio = std::exp(log_prob - b.old_log_probs[s]);
        const double a = b.advantages[s];
        const double v = b.values[s];
        const double r = b.returns[s];
        if constexpr (k_ppo) {
            policy_loss -= std::min(a * ratio, a * std::clamp(ratio, 1 - k_clip, 1 + k_clip));
            const double v_clipped = b.old_values[s] + std::clamp(v - b.old_values[s], -k_clip, k_clip);
            value_loss += loss.clip_range_vf > 0 ? 0.5 * std::max((r - v) * (r - v), (r - v_clipped) * (r - v_clipped))
                                                 : 0.5 * (r - v) * (r - v);
            if (std::abs(ratio - 1) > k_clip) clipped += 1;
        } else {
            policy_loss -= a * log_prob;
            value_loss += (r - v) * (r - v);
        }
        entropy_loss -= dist.entropy(b.params.row(i).data());
        approx_kl += (ratio - 1) - std::log(ratio);
    }
    INFO(describe(loss) << ", " << Dist::name);
    CHECK(stats.policy_loss == Approx(policy_loss / k_batch).epsilon(1e-12));
    CHECK(stats.value_loss == Approx(value_loss / k_batch).epsilon(1e-12));
    CHECK(stats.entropy_loss == Approx(entropy_loss / k_batch).epsilon(1e-12));
    CHECK(stats.approx_kl == Approx(approx_kl / k_batch).epsilon(1e-12));
    CHECK(stats.approx_kl > 0);
    CHECK(stats.clip_fraction == clipped / k_batch);
    // By construction two ratios in three leave [0.8, 1.2]; A2C never clips.
    CHECK(stats.clip_fraction == (k_ppo ? 2.0 / 3.0 : 0.0));
}

} // namespace

TEST_CASE("ppo per-sample gradients equal finite differences of the per-sample loss", "[rl][losses][ppo]") {
    gbrl::rng random(21);
    for (const gbrl::rl::ppo& loss : ppo_losses()) {
        check_per_sample_gradients(loss, categorical_3(), random);
        check_per_sample_gradients(loss, gaussian_2(), random);
    }
}

TEST_CASE("a2c per-sample gradients equal finite differences of the per-sample loss", "[rl][losses][a2c]") {
    gbrl::rng random(22);
    for (const gbrl::rl::a2c& loss : a2c_losses()) {
        check_per_sample_gradients(loss, categorical_3(), random);
        check_per_sample_gradients(loss, gaussian_2(), random);
    }
}

TEST_CASE("awr per-sample gradients equal finite differences of the per-sample loss", "[rl][losses][awr]") {
    gbrl::rng random(26);
    for (const gbrl::rl::awr& loss : awr_losses()) {
        check_per_sample_gradients(loss, categorical_3(), random);
        check_per_sample_gradients(loss, gaussian_2(), random);
        check_mean_gradients(loss, categorical_3(), random);
        check_log_std_gradient(loss, random);
    }
}

TEST_CASE("per-sample gradients are B times the finite-difference gradient of the mean minibatch loss",
          "[rl][losses][ppo][a2c]") {
    gbrl::rng random(23);
    for (const gbrl::rl::ppo& loss : ppo_losses()) {
        check_mean_gradients(loss, categorical_3(), random);
        check_mean_gradients(loss, gaussian_2(), random);
    }
    for (const gbrl::rl::a2c& loss : a2c_losses()) {
        check_mean_gradients(loss, categorical_3(), random);
        check_mean_gradients(loss, gaussian_2(), random);
    }
}

TEST_CASE("the gaussian log_std gradient equals the finite difference of the mean loss", "[rl][losses][gaussian]") {
    gbrl::rng random(24);
    for (const gbrl::rl::ppo& loss : ppo_losses()) check_log_std_gradient(loss, random);
    for (const gbrl::rl::a2c& loss : a2c_losses()) check_log_std_gradient(loss, random);
    // Other distributions have no log_std gradient.
    const gbrl::rl::categorical dist = categorical_3();
    const minibatch b = make_minibatch(dist, random);
    CHECK(gbrl::rl::compute_loss_gradients(gbrl::rl::ppo{}, dist, b.view()).distribution_parameters.empty());
}

TEST_CASE("loss statistics equal their direct computation", "[rl][losses][ppo][a2c]") {
    gbrl::rng random(25);
    for (const gbrl::rl::ppo& loss : ppo_losses()) {
        check_statistics(loss, categorical_3(), random);
        check_statistics(loss, gaussian_2(), random);
    }
    for (const gbrl::rl::a2c& loss : a2c_losses()) {
        check_statistics(loss, categorical_3(), random);
        check_statistics(loss, gaussian_2(), random);
    }
}

TEST_CASE("the ppo surrogate's derivative is exactly zero where the clipped term is the minimum", "[rl][losses][ppo]") {
    gbrl::rng random(26);
    const gbrl::rl::ppo loss{k_clip, 0.0, 0.0, k_vf_coef};
    const auto check = [&](const auto& dist) {
        const minibatch b = make_minibatch(dist, random);
        const gbrl::rl::loss_gradients g = gbrl::rl::compute_loss_gradients(loss, dist, b.view());
        int n_clipped = 0;
        int n_unclipped = 0;
        for (index_t i = 0; i < k_batch; ++i) {
            const auto s = static_cast<std::size_t>(i);
            const double log_prob = dist.log_prob(b.params.row(i).data(), b.actions.row(i).data());
            const double ratio = std::exp(log_prob - b.old_log_probs[s]);
            const double a = b.advantages[s];
            const gbrl::rl::term surrogate = loss.policy_term(log_prob, b.old_log_probs[s], a).value;
            INFO(std::string(std::remove_cvref_t<decltype(dist)>::name)
                 << ", sample " << i << ", ratio " << ratio << ", advantage " << a);
            if ((a > 0 && ratio > 1 + k_clip) || (a < 0 && ratio < 1 - k_clip)) {
                ++n_clipped;
                CHECK(surrogate.derivative == 0.0);
                // With no entropy bonus the whole policy row is then exactly 0.
                for (int k = 0; k < dist.n_params(); ++k) CHECK(g.policy(i, k) == 0.0f);
            } else {
                ++n_unclipped;
                CHECK(surrogate.derivative == -a * ratio);
            }
        }
        CHECK(n_clipped == k_batch / 3);
        CHECK(n_unclipped == k_batch - k_batch / 3);
    };
    check(categorical_3());
    check(gaussian_2());
}

TEST_CASE("ppo value clipping's derivative is zero where the clipped error is the larger one", "[rl][losses][ppo]") {
    gbrl::rng random(27);
    const gbrl::rl::ppo loss{k_clip, k_clip, 0.0, k_vf_coef};
    const gbrl::rl::categorical dist = categorical_3();
    const minibatch b = make_minibatch(dist, random);
    const gbrl::rl::loss_gradients g = gbrl::rl::compute_loss_gradients(loss, dist, b.view());
    int n_zero = 0;
    int n_unclipped = 0;
    for (index_t i = 0; i < k_batch; ++i) {
        const auto s = static_cast<std::size_t>(i);
        const double v = b.values[s];
        const double r = b.returns[s];
        const double change = v - b.old_values[s];
        const double v_clipped = b.old_values[s] + std::clamp(change, -k_clip, k_clip);
        INFO("sample " << i << ", V " << v << ", V_old " << b.old_values[s] << ", R " << r);
        if (std::abs(change) > k_clip && (r - v_clipped) * (r - v_clipped) > (r - v) * (r - v)) {
            ++n_zero;
            CHECK(g.value[s] == 0.0f);
        } else {
            ++n_unclipped;
            CHECK(g.value[s] == static_cast<float>(k_vf_coef * (v - r)));
        }
    }
    // Both branches occur in the batch.
    CHECK(n_zero > 0);
    CHECK(n_unclipped > n_zero);
}
