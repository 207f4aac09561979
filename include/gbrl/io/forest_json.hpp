#pragma once
// JSON form of the forests: one array per node field (structure of arrays, as stored in memory).

#include "gbrl/io/detail/json_reading.hpp"
#include "gbrl/tree/greedy_forest.hpp"
#include "gbrl/tree/oblivious_forest.hpp"

#include <nlohmann/json.hpp>
#include <vector>

namespace gbrl {

namespace detail {

template <class T, class Node, class Get> std::vector<T> column(const std::vector<Node>& nodes, Get get) {
    std::vector<T> values;
    values.reserve(nodes.size());
    for (const Node& node : nodes) values.push_back(get(node));
    return values;
}

inline nlohmann::json conditions_to_json(const std::vector<split_condition>& conditions) {
    return {{"feature", column<std::int32_t>(conditions, [](const split_condition& c) { return c.feature; })},
            {"threshold", column<float>(conditions, [](const split_condition& c) { return c.threshold; })},
            {"category", column<std::int32_t>(conditions, [](const split_condition& c) { return c.category; })}};
}

inline std::vector<split_condition> conditions_from_json(const nlohmann::json& object) {
    const auto feature = read_field<std::vector<std::int32_t>>(object, "feature");
    const auto threshold = read_field<std::vector<float>>(object, "threshold");
    const auto category = read_field<std::vector<std::int32_t>>(object, "category");
    require<model_file_error>(feature.size() == threshold.size() && feature.size() == category.size(),
                              "model file: condition arrays have different lengths");
    std::vector<split_condition> conditions(feature.size());
    for (std::size_t k = 0; k < conditions.size(); ++k) conditions[k] = {feature[k], threshold[k], category[k]};
    return conditions;
}

} // namespace detail

inline nlohmann::json forest_to_json(const greedy_forest& forest) {
    std::vector<split_condition> conditions =
        detail::column<split_condition>(forest.nodes(), [](const greedy_node& n) { return n.condition; });
    return {{"conditions", detail::conditions_to_json(conditions)},
            {"left", detail::column<std::int32_t>(forest.nodes(), [](const greedy_node& n) { return n.left; })},
            {"leaf", detail::column<std::int32_t>(forest.nodes(), [](const greedy_node& n) { return n.leaf; })},
            {"node_begin", forest.node_begin()},
            {"leaf_begin", forest.leaf_begin()},
            {"leaf_values", forest.leaf_values()},
            {"covers", forest.covers()},
            {"gains", forest.gains()}};
}

inline nlohmann::json forest_to_json(const oblivious_forest& forest) {
    return {{"conditions", detail::conditions_to_json(forest.conditions())},
            {"level_begin", forest.level_begin()},
            {"leaf_begin", forest.leaf_begin()},
            {"leaf_values", forest.leaf_values()},
            {"leaf_covers", forest.leaf_covers()},
            {"level_gains", forest.level_gains()}};
}

/// Reads and checks a forest of the given type. Files of version 1 hold no growth statistics: their
/// trees load as unrecorded (growth_statistics.hpp).
template <class Forest>
Forest forest_from_json(const nlohmann::json& object, index_t n_outputs, index_t n_numeric,
                        const std::vector<std::int32_t>& category_counts, bool has_statistics) {
    const auto statistics = [&](const char* name) {
        return has_statistics ? detail::read_field<std::vector<float>>(object, name) : std::vector<float>{};
    };
    auto conditions = detail::conditions_from_json(detail::field(object, "conditions"));
    auto leaf_values = detail::read_field<std::vector<float>>(object, "leaf_values");
    auto leaf_begin = detail::read_field<std::vector<index_t>>(object, "leaf_begin");
    if constexpr (std::is_same_v<Forest, greedy_forest>) {
        const auto left = detail::read_field<std::vector<std::int32_t>>(object, "left");
        const auto leaf = detail::read_field<std::vector<std::int32_t>>(object, "leaf");
        detail::require<model_file_error>(left.size() == conditions.size() && leaf.size() == conditions.size(),
                                          "model file: node arrays have different lengths");
        std::vector<greedy_node> nodes(conditions.size());
        for (std::size_t k = 0; k < nodes.size(); ++k) nodes[k] = {conditions[k], left[k], leaf[k]};
        return greedy_forest::from_arrays(n_outputs, n_numeric, category_counts, std::move(nodes),
                                          std::move(leaf_values),
                                          detail::read_field<std::vector<index_t>>(object, "node_begin"),
                                          std::move(leaf_begin), statistics("covers"), statistics("gains"));
    } else {
        return oblivious_forest::from_arrays(
            n_outputs, n_numeric, category_counts, std::move(conditions), std::move(leaf_values),
            detail::read_field<std::vector<index_t>>(object, "level_begin"), std::move(leaf_begin),
            statistics("leaf_covers"), statistics("level_gains"));
    }
}

} // namespace gbrl
