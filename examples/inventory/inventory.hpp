#pragma once
// A small inventory problem with mixed observations: the example environment of docs/environments.md.
//
// A shop sells one product per episode (drawn at reset) over 28 days. Each morning the manager sees the
// weekday, the product, the stock on the shelf, and the promotion running today, and orders 0, 5, 10
// or 15 units that arrive at once. Customers then buy min(stock, demand), where demand depends on the
// product, the weekday (weekends are busy) and the promotion. Unsold units cost a holding fee per night;
// a customer sent away costs goodwill. The right order depends on all three categorical columns.
//
// - weekday and product: closed categorical columns (their vocabularies are fixed, steps return codes);
// - promotion: an open column: campaign names are made up as the shop goes ("week-3-sale"), so the
//   environment reports it as a string and the trainer interns new names as they appear;
// - stock and day of the episode: numeric columns.

#include <gbrl/core/error.hpp>
#include <gbrl/core/rng.hpp>
#include <gbrl/rl/envs/env_state.hpp>
#include <gbrl/rl/envs/environment.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace inventory_example {

class inventory {
  public:
    static constexpr std::string_view k_id = "Inventory-v0";
    /// The episode is four weeks; gbrl::time_limit<inventory>{} truncates it there.
    static constexpr gbrl::index_t k_max_episode_steps = 28;
    static constexpr int k_capacity = 40;
    static constexpr std::array<int, 4> k_order_sizes = {0, 5, 10, 15};

    using action_type = int; // index into k_order_sizes
    /// numeric {stock / capacity, day / 28}; codes {weekday, product}; open {promotion}.
    using observation_type = gbrl::mixed_observation<2, 2, 1>;

    inventory() = default;
    explicit inventory(std::uint64_t seed) : random_(seed) {}

    [[nodiscard]] static gbrl::discrete_space action_space() { return {4}; }
    [[nodiscard]] static gbrl::box_space observation_space() { return {{0, 0}, {1, 1}, {2}}; }
    /// Built once: steps never touch these strings.
    [[nodiscard]] static const gbrl::categorical_space& categorical_space() {
        static const gbrl::categorical_space space{{
            {"weekday", {"Mon", "Tue", "Wed", "Thu", "Fri", "Sat", "Sun"}, false},
            {"product", {"apples", "bread", "milk", "fish"}, false},
            {"promotion", {"none"}, true},
        }};
        return space;
    }

    observation_type reset(std::uint64_t seed) {
        random_.reseed(seed);
        return reset();
    }
    observation_type reset() {
        product_ = static_cast<int>(random_.below(4));
        weekday_ = static_cast<int>(random_.below(7));
        stock_ = static_cast<int>(random_.below(11));
        day_ = 0;
        campaign_ = 0;
        promotion_days_left_ = 0;
        running_ = true;
        return observe();
    }

    gbrl::step_result<observation_type> step(action_type action) {
        gbrl::detail::require(running_, k_id, ": step() called before reset()");
        gbrl::detail::check_action(action_space(), action, k_id);
        stock_ = std::min(k_capacity, stock_ + k_order_sizes[static_cast<std::size_t>(action)]);
        const int demand = draw_demand();
        const int sold = std::min(stock_, demand);
        stock_ -= sold;
        const double reward = k_price[product_] * sold - k_unit_cost[product_] * k_order_sizes[action] -
                              k_holding_cost * stock_ - k_goodwill_cost * (demand - sold);
        // Fish spoils overnight: what is left is thrown away.
        if (product_ == 3) stock_ = 0;
        ++day_;
        weekday_ = (weekday_ + 1) % 7;
        advance_promotion();
        return {observe(), reward / 10.0, false, false};
    }

    /// Portable state for checkpoints (see docs/environments.md and gbrl/rl/envs/env_state.hpp).
    [[nodiscard]] nlohmann::json save_state() const {
        nlohmann::json out = gbrl::env_state_header(k_state_format, 1, k_id);
        out["product"] = product_;
        out["weekday"] = weekday_;
        out["stock"] = stock_;
        out["day"] = day_;
        out["campaign"] = campaign_;
        out["promotion_days_left"] = promotion_days_left_;
        out["running"] = running_;
        out["rng"] = gbrl::rng_state_json(random_);
        return out;
    }
    /// Loads what save_state() wrote: every field exactly of its type and inside the range a step can
    /// reach, else gbrl::value_error naming the field (and nothing changes).
    void load_state(const nlohmann::json& saved) {
        const gbrl::env_state_reader in(
            saved, k_id, k_state_format, 1,
            {"product", "weekday", "stock", "day", "campaign", "promotion_days_left", "running", "rng"});
        const auto within = [&](const char* name, int low, int high) {
            const int value = in.read<int>(name);
            in.require(value >= low && value <= high, name, "is ", value, ", outside [", low, ", ", high, "]");
            return value;
        };
        const int product = within("product", 0, 3);
        const int weekday = within("weekday", 0, 6);
        const int stock = within("stock", 0, k_capacity);
        const int day = within("day", 0, std::numeric_limits<int>::max() - 1);
        const int campaign = within("campaign", 0, std::numeric_limits<int>::max() - 1);
        const int promotion_days_left = within("promotion_days_left", 0, 3);
        const bool running = in.read<bool>("running");
        const gbrl::rng random = in.read_rng("rng");
        product_ = product;
        weekday_ = weekday;
        stock_ = stock;
        day_ = day;
        campaign_ = campaign;
        promotion_days_left_ = promotion_days_left;
        running_ = running;
        random_ = random;
    }

  private:
    static constexpr std::string_view k_state_format = "gbrl.inventory_example";
    static constexpr std::array<double, 4> k_price = {1.0, 0.8, 0.6, 2.0};
    static constexpr std::array<double, 4> k_unit_cost = {0.4, 0.3, 0.25, 1.2};
    static constexpr std::array<double, 4> k_base_demand = {6, 9, 12, 4};
    static constexpr double k_holding_cost = 0.05;
    static constexpr double k_goodwill_cost = 0.5;

    observation_type observe() const {
        observation_type o;
        o.numeric = {static_cast<float>(stock_) / k_capacity, static_cast<float>(day_) / k_max_episode_steps};
        o.codes = {weekday_, product_};
        // The one string a step builds, and only on promotion days: campaigns are open-ended names.
        o.open_values[0] = promotion_days_left_ > 0 ? "campaign-" + std::to_string(campaign_) : "none";
        return o;
    }

    int draw_demand() {
        double mean = k_base_demand[static_cast<std::size_t>(product_)];
        if (weekday_ >= 5) mean *= 1.8; // Saturday and Sunday
        if (promotion_days_left_ > 0) mean *= 1.5;
        // A Poisson draw by inversion: exact for these small means.
        const double u = random_.uniform();
        double probability = std::exp(-mean), cumulative = probability;
        int k = 0;
        while (u > cumulative && k < 100) {
            ++k;
            probability *= mean / k;
            cumulative += probability;
        }
        return k;
    }

    void advance_promotion() {
        if (promotion_days_left_ > 0) {
            --promotion_days_left_;
        } else if (random_.uniform() < 0.1) {
            ++campaign_;
            promotion_days_left_ = 3;
        }
    }

    gbrl::rng random_;
    int product_ = 0;
    int weekday_ = 0;
    int stock_ = 0;
    int day_ = 0;
    int campaign_ = 0;
    int promotion_days_left_ = 0;
    bool running_ = false;
};

} // namespace inventory_example
