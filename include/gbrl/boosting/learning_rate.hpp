#pragma once
// Learning rates per slice of the outputs, each with a schedule over the tree index.

#include "gbrl/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace gbrl {

enum class schedule_kind { constant, linear };

NLOHMANN_JSON_SERIALIZE_ENUM(schedule_kind, {{schedule_kind::constant, "constant"}, {schedule_kind::linear, "linear"}})

/// constant: init every tree. linear: init + (stop - init) * min(t, n_trees) / n_trees for tree t,
/// so tree 0 gets init and every tree from n_trees on gets stop.
struct lr_schedule {
    schedule_kind kind = schedule_kind::constant;
    double init = 0.1;
    double stop = 0.1;
    long long n_trees = 0; ///< length of a linear schedule, > 0

    [[nodiscard]] double at(long long tree) const {
        if (kind == schedule_kind::constant) return init;
        const double progress = static_cast<double>(std::min(tree, n_trees)) / static_cast<double>(n_trees);
        return init + (stop - init) * progress;
    }

    friend bool operator==(const lr_schedule&, const lr_schedule&) = default;
    NLOHMANN_DEFINE_TYPE_INTRUSIVE_WITH_DEFAULT(lr_schedule, kind, init, stop, n_trees)
};

/// Outputs [begin, end) share one schedule.
struct lr_slice {
    int begin = 0;
    int end = 0;
    lr_schedule schedule;

    friend bool operator==(const lr_slice&, const lr_slice&) = default;
    NLOHMANN_DEFINE_TYPE_INTRUSIVE_WITH_DEFAULT(lr_slice, begin, end, schedule)
};

namespace detail {

/// Throws unless the slices partition [0, n_outputs): each inside, none overlapping, none missing,
/// every rate finite and non-negative, every linear schedule of positive length.
inline void validate_slices(const std::vector<lr_slice>& slices, int n_outputs) {
    require(!slices.empty(), "at least one learning-rate slice is needed");
    std::vector<int> owner(static_cast<std::size_t>(n_outputs), -1);
    for (std::size_t s = 0; s < slices.size(); ++s) {
        const lr_slice& slice = slices[s];
        require(slice.begin >= 0 && slice.begin < slice.end && slice.end <= n_outputs, "learning-rate slice ", s, " [",
                slice.begin, ", ", slice.end, ") is not a non-empty range inside the ", n_outputs, " outputs");
        for (int d = slice.begin; d < slice.end; ++d) {
            require(owner[static_cast<std::size_t>(d)] < 0, "learning-rate slice ", s, " [", slice.begin, ", ",
                    slice.end, ") overlaps slice ", owner[static_cast<std::size_t>(d)], " at output ", d);
            owner[static_cast<std::size_t>(d)] = static_cast<int>(s);
        }
        const lr_schedule& schedule = slice.schedule;
        require(std::isfinite(schedule.init) && schedule.init >= 0 && std::isfinite(schedule.stop) &&
                    schedule.stop >= 0,
                "learning-rate slice ", s, " has rates ", schedule.init, " -> ", schedule.stop,
                "; rates must be finite and >= 0");
        require(schedule.kind == schedule_kind::constant || schedule.n_trees > 0, "learning-rate slice ", s,
                " is linear over ", schedule.n_trees, " trees; it needs at least 1");
    }
    for (int d = 0; d < n_outputs; ++d)
        require(owner[static_cast<std::size_t>(d)] >= 0, "output ", d, " is in no learning-rate slice");
}

} // namespace detail
} // namespace gbrl
