#pragma once
// Graphviz DOT drawings of trained trees: one tree, a range of trees (one cluster each), or a summary
// of a whole range (which feature is split on after which). The library writes the text; render it
// with `dot -Tsvg file.dot -o file.svg` (Debian's graphviz).
//
// A node shows its test as the sample's way right ("angle > 0.021", "colour == red", with the
// category's string from the model's dictionary), the edges say no / yes, a leaf shows its values
// per output, and where the tree's growth statistics were recorded, each node its cover (n = rows
// that reached it when the tree was grown) and each split its gain.

#include "gbrl/boosting/ensemble.hpp"
#include "gbrl/core/error.hpp"
#include "gbrl/tree/tree_splits.hpp"

#include <algorithm>
#include <locale>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace gbrl {

/// What a drawing shows.
struct dot_options {
    /// One name per feature of the unified index space (numeric columns, then categorical); empty:
    /// "x0", "x1", ... for numeric and "c0", ... for categorical columns.
    std::vector<std::string> feature_names;
    /// One name per output shown in leaves; empty: "out0", "out1", ...
    std::vector<std::string> output_names;
    int precision = 4;           ///< significant digits of thresholds, leaf values, gains
    bool show_statistics = true; ///< covers and gains, where the tree recorded them
    int max_oblivious_depth = 8; ///< deeper oblivious trees are drawn as their level list only
    /// The summary leaves out feature-to-feature edges seen less often than this fraction of the most
    /// frequent one (with 50 features, thousands of rare pairs would hide the structure); 0 keeps all.
    double summary_min_edge_fraction = 0.01;
};

namespace detail {

/// A DOT double-quoted string's content: backslashes, quotes and line breaks escaped.
inline std::string dot_escape(const std::string& text) {
    std::string out;
    out.reserve(text.size());
    for (const char c : text) {
        if (c == '\\' || c == '"') out += '\\';
        if (c == '\n') {
            out += "\\n";
            continue;
        }
        out += c;
    }
    return out;
}

/// Numbers in the C locale, whatever the program's global locale says.
inline std::string dot_number(double value, int precision) {
    std::ostringstream out;
    out.imbue(std::locale::classic());
    out.precision(precision);
    out << (value == 0 ? 0.0 : value); // no "-0" for a negative zero
    return out.str();
}

/// Names and formatting shared by the drawings of one model.
class dot_labels {
  public:
    template <class Ensemble>
    dot_labels(const Ensemble& model, const dot_options& options)
        : options_(options), n_numeric_(model.settings().n_numeric), n_outputs_(model.settings().n_outputs),
          categories_(model.categories()) {
        const index_t n_features = model.settings().n_numeric + model.settings().n_categorical;
        require<value_error>(
            options.feature_names.empty() || static_cast<index_t>(options.feature_names.size()) == n_features,
            "dot_options: ", options.feature_names.size(), " feature names for ", n_features, " features");
        require<value_error>(
            options.output_names.empty() || static_cast<index_t>(options.output_names.size()) == n_outputs_,
            "dot_options: ", options.output_names.size(), " output names for ", n_outputs_, " outputs");
        require<value_error>(options.precision >= 1 && options.precision <= 17, "dot_options: precision ",
                             options.precision, " is not in [1, 17]");
        require<value_error>(options.summary_min_edge_fraction >= 0 && options.summary_min_edge_fraction <= 1,
                             "dot_options: summary_min_edge_fraction ", options.summary_min_edge_fraction,
                             " is not in [0, 1]");
    }

    [[nodiscard]] std::string feature(index_t f) const {
        if (!options_.feature_names.empty()) return options_.feature_names[static_cast<std::size_t>(f)];
        return f < n_numeric_ ? concat("x", f) : concat("c", f - n_numeric_);
    }
    [[nodiscard]] std::string number(double value) const { return dot_number(value, options_.precision); }
    /// The test that sends a sample right.
    [[nodiscard]] std::string condition(const split_condition& c) const {
        if (c.feature < n_numeric_) return feature(c.feature) + " > " + number(c.threshold);
        const auto& names = categories_.names(static_cast<int>(c.feature - n_numeric_));
        return feature(c.feature) + " == " + names[static_cast<std::size_t>(c.category)];
    }
    [[nodiscard]] std::string leaf(const float* values) const {
        std::string text;
        for (index_t d = 0; d < n_outputs_; ++d) {
            if (d > 0) text += '\n';
            text += (options_.output_names.empty() ? concat("out", d)
                                                   : options_.output_names[static_cast<std::size_t>(d)]) +
                    " = " + number(values[d]);
        }
        return text;
    }
    [[nodiscard]] const dot_options& options() const { return options_; }
    [[nodiscard]] index_t n_outputs() const { return n_outputs_; }

  private:
    const dot_options& options_;
    index_t n_numeric_;
    index_t n_outputs_;
    const category_dictionary& categories_;
};

inline void dot_node(std::ostringstream& out, const std::string& id, const std::string& label, bool leaf) {
    out << "  " << id << " [label=\"" << dot_escape(label) << "\"" << (leaf ? ", shape=box, style=rounded" : "")
        << "];\n";
}

inline void dot_edge(std::ostringstream& out, const std::string& from, const std::string& to, bool right) {
    out << "  " << from << " -> " << to << " [label=\"" << (right ? "yes" : "no") << "\"];\n";
}

inline std::string with_statistics(std::string label, bool recorded, const dot_labels& labels, double cover,
                                   double gain, bool split) {
    if (!recorded || !labels.options().show_statistics) return label;
    label += concat("\nn = ", labels.number(cover));
    if (split) label += "\ngain = " + labels.number(gain);
    return label;
}

/// The nodes and edges of greedy tree t, node ids prefixed so that several trees share a graph.
inline void dot_tree_body(std::ostringstream& out, const greedy_forest& forest, index_t tree, const std::string& prefix,
                          const dot_labels& labels) {
    const auto t = static_cast<std::size_t>(tree);
    const index_t first = forest.node_begin()[t];
    const bool recorded = forest.has_statistics(tree);
    for (index_t k = 0; k < forest.node_begin()[t + 1] - first; ++k) {
        const auto at = static_cast<std::size_t>(first + k);
        const greedy_node& node = forest.nodes()[at];
        const std::string id = prefix + concat("n", k);
        const std::string label =
            node.is_leaf()
                ? labels.leaf(forest.leaf_values().data() + forest.leaf_begin()[t] + node.leaf * labels.n_outputs())
                : labels.condition(node.condition);
        dot_node(out, id,
                 with_statistics(label, recorded, labels, forest.covers()[at], forest.gains()[at], !node.is_leaf()),
                 node.is_leaf());
        if (!node.is_leaf()) {
            dot_edge(out, id, prefix + concat("n", node.left), false);
            dot_edge(out, id, prefix + concat("n", node.left + 1), true);
        }
    }
}

/// Oblivious tree t as the complete tree its levels define (node g of level l is heap node
/// 2^l - 1 + g; leaf k is the decisions' bit string, root first).
inline void dot_tree_body(std::ostringstream& out, const oblivious_forest& forest, index_t tree,
                          const std::string& prefix, const dot_labels& labels) {
    const auto t = static_cast<std::size_t>(tree);
    const index_t depth = forest.depth(tree);
    const bool recorded = forest.has_statistics(tree);
    const split_condition* levels = forest.conditions().data() + forest.level_begin()[t];
    const float* gains = forest.level_gains().data() + forest.level_begin()[t];
    const float* leaves = forest.leaf_values().data() + forest.leaf_begin()[t];
    const float* covers = forest.leaf_covers().data() + forest.leaf_begin()[t] / labels.n_outputs();
    if (depth > labels.options().max_oblivious_depth) { // 2^depth leaves would not be readable
        std::string label = concat("oblivious tree ", tree, ", depth ", depth, ", ", index_t{1} << depth, " leaves");
        for (index_t l = 0; l < depth; ++l) label += concat("\nlevel ", l, ": ", labels.condition(levels[l]));
        dot_node(out, prefix + "n0", label, true);
        return;
    }
    for (index_t l = 0; l <= depth; ++l) {
        const index_t width = index_t{1} << l;
        for (index_t g = 0; g < width; ++g) {
            const index_t heap = width - 1 + g;
            // A node's cover: the leaves under it, contiguous in bit-string order.
            const index_t span = index_t{1} << (depth - l);
            double cover = 0;
            for (index_t k = g * span; k < (g + 1) * span; ++k) cover += covers[k];
            const std::string id = prefix + concat("n", heap);
            if (l == depth) {
                dot_node(
                    out, id,
                    with_statistics(labels.leaf(leaves + g * labels.n_outputs()), recorded, labels, cover, 0, false),
                    true);
                continue;
            }
            dot_node(out, id, with_statistics(labels.condition(levels[l]), recorded, labels, cover, gains[l], g == 0),
                     false);
            dot_edge(out, id, prefix + concat("n", 2 * heap + 1), false);
            dot_edge(out, id, prefix + concat("n", 2 * heap + 2), true);
        }
    }
}

template <class Ensemble> void check_tree_range(const Ensemble& model, tree_range range) {
    require<value_error>(range.first >= 0 && range.first < range.last && range.last <= model.n_trees(), "tree range [",
                         range.first, ", ", range.last, ") is not a non-empty range inside the ", model.n_trees(),
                         " trees");
}

} // namespace detail

/// Trees [range.first, range.last) as one DOT graph, each tree a cluster titled by its index.
template <class Ensemble>
std::string trees_to_dot(const Ensemble& model, tree_range range, const dot_options& options = {}) {
    detail::check_tree_range(model, range);
    const detail::dot_labels labels(model, options);
    std::ostringstream out;
    out << "digraph gbrl_trees {\n  node [fontname=\"Helvetica\", fontsize=10];\n  edge [fontsize=9];\n";
    for (index_t t = range.first; t < range.last; ++t) {
        out << " subgraph cluster_" << t << " {\n  label=\"tree " << t << "\";\n";
        detail::dot_tree_body(out, model.forest(), t, detail::concat("t", t, "_"), labels);
        out << " }\n";
    }
    out << "}\n";
    return out.str();
}

/// One tree as a DOT graph.
template <class Ensemble>
std::string tree_to_dot(const Ensemble& model, index_t tree, const dot_options& options = {}) {
    return trees_to_dot(model, {tree, tree + 1}, options);
}

/// A summary of trees [range.first, range.last): one node per feature split on (its split count and,
/// where recorded, total gain), an edge from "root" to each feature a tree's first split tests, and
/// an edge from feature a to feature b for every split on b directly below a split on a (greedy:
/// child node; oblivious: next level), labelled with its count and drawn thicker the more often
/// (pairs rarer than options.summary_min_edge_fraction of the most frequent one are counted in a note).
template <class Ensemble>
std::string ensemble_summary_to_dot(const Ensemble& model, tree_range range, const dot_options& options = {}) {
    detail::check_tree_range(model, range);
    const detail::dot_labels labels(model, options);
    const auto& forest = model.forest();
    std::map<index_t, std::pair<index_t, double>> features; // feature -> (splits, gain)
    std::map<std::pair<index_t, index_t>, index_t> edges;   // (parent feature or -1 for root, child) -> count
    bool all_recorded = true;
    for (index_t t = range.first; t < range.last; ++t) {
        all_recorded = all_recorded && forest.has_statistics(t);
        for_each_split(forest, t, [&](const split_condition& c, float gain) {
            auto& [count, total] = features[c.feature];
            ++count;
            total += gain;
        });
        if constexpr (requires { forest.nodes(); }) {
            const auto first = forest.node_begin()[static_cast<std::size_t>(t)];
            const greedy_node* nodes = forest.nodes().data() + first;
            const index_t n_nodes = forest.node_begin()[static_cast<std::size_t>(t) + 1] - first;
            if (n_nodes > 0 && !nodes[0].is_leaf()) ++edges[{-1, nodes[0].condition.feature}];
            for (index_t k = 0; k < n_nodes; ++k) {
                if (nodes[k].is_leaf()) continue;
                for (const std::int32_t child : {nodes[k].left, nodes[k].left + 1})
                    if (!nodes[child].is_leaf()) ++edges[{nodes[k].condition.feature, nodes[child].condition.feature}];
            }
        } else {
            const split_condition* levels =
                forest.conditions().data() + forest.level_begin()[static_cast<std::size_t>(t)];
            const index_t depth = forest.depth(t);
            if (depth > 0) ++edges[{-1, levels[0].feature}];
            for (index_t l = 0; l + 1 < depth; ++l) ++edges[{levels[l].feature, levels[l + 1].feature}];
        }
    }
    index_t most = 1;
    for (const auto& [edge, count] : edges) most = std::max(most, count);
    std::ostringstream out;
    out << "digraph gbrl_summary {\n  node [fontname=\"Helvetica\", fontsize=10];\n  edge [fontsize=9];\n";
    out << "  label=\"trees " << range.first << " to " << range.last - 1 << "\";\n";
    out << "  root [label=\"first split\", shape=plaintext];\n";
    for (const auto& [f, stats] : features) {
        std::string label = labels.feature(f) + detail::concat("\n", stats.first, " splits");
        if (all_recorded && options.show_statistics) label += "\ngain " + labels.number(stats.second);
        detail::dot_node(out, detail::concat("f", f), label, false);
    }
    index_t left_out = 0;
    for (const auto& [edge, count] : edges) {
        if (edge.first >= 0 &&
            static_cast<double>(count) < options.summary_min_edge_fraction * static_cast<double>(most)) {
            ++left_out;
            continue;
        }
        out << "  " << (edge.first < 0 ? std::string("root") : detail::concat("f", edge.first)) << " -> "
            << detail::concat("f", edge.second) << " [label=\"" << count << "\", penwidth="
            << detail::dot_number(0.5 + 4.5 * static_cast<double>(count) / static_cast<double>(most), 3) << "];\n";
    }
    if (left_out > 0) out << "  note [shape=plaintext, label=\"" << left_out << " rarer feature pairs not drawn\"];\n";
    out << "}\n";
    return out.str();
}

} // namespace gbrl
