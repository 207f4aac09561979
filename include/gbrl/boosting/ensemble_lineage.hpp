#pragma once
// Which trees (and bias) an ensemble's predictions are made of, so that a prediction cache is only
// ever brought up to date by an ensemble whose trees it holds.
//
// A cache records the lineage that last updated it and how many trees it holds. Each ensemble has a
// lineage with an id unique in the process, across all ensemble types. A copy starts a lineage of
// its own that shares its source's first n trees (n at the time of the copy): a cache of at most n
// trees made by the source is still the copy's, but once either trains on, a cache holding the
// newer trees of one is refused by the other, where a shared id would let it go silently stale.
// Changing the bias starts a lineage that shares nothing, since every cache made before holds the
// old bias.

#include "gbrl/core/config.hpp"

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace gbrl::detail {

/// How many lineages back a copy remembers: a cache made k copies ago, for k up to this, is still
/// accepted (where its trees are shared); older ones are refused as not this ensemble's.
inline constexpr std::size_t k_max_lineage_ancestors = 16;

class ensemble_lineage {
  public:
    ensemble_lineage() : id_(next_id()) {}
    /// A lineage of its own that shares `other`'s trees so far.
    ensemble_lineage(const ensemble_lineage& other) : id_(next_id()), trees_(other.trees_) {
        ancestors_.reserve(std::min(other.ancestors_.size() + 1, k_max_lineage_ancestors));
        ancestors_.push_back({other.id_, other.trees_});
        for (const ancestor& a : other.ancestors_) {
            if (ancestors_.size() == k_max_lineage_ancestors) break;
            ancestors_.push_back({a.id, std::min(a.shared_trees, other.trees_)});
        }
    }
    ensemble_lineage& operator=(const ensemble_lineage& other) {
        if (this != &other) *this = ensemble_lineage(other);
        return *this;
    }
    /// The moved-from ensemble has none of the lineage's trees left: it gets a fresh one.
    ensemble_lineage(ensemble_lineage&& other) noexcept
        : id_(other.id_), trees_(other.trees_), ancestors_(std::move(other.ancestors_)) {
        other.restart(0);
    }
    ensemble_lineage& operator=(ensemble_lineage&& other) noexcept {
        if (this != &other) {
            id_ = other.id_;
            trees_ = other.trees_;
            ancestors_ = std::move(other.ancestors_);
            other.restart(0);
        }
        return *this;
    }
    ~ensemble_lineage() = default;

    /// The id a cache updated by this ensemble records.
    [[nodiscard]] std::uint64_t id() const { return id_; }
    /// Called whenever the ensemble's tree count changes.
    void set_trees(index_t n_trees) { trees_ = n_trees; }
    /// Shares nothing with any cache made before (a new bias); the ensemble now has n_trees trees.
    void restart(index_t n_trees) noexcept {
        id_ = next_id();
        trees_ = n_trees;
        ancestors_.clear();
    }

    /// Whether a cache that lineage `owner` last updated, holding `cache_trees` trees, holds this
    /// ensemble's first cache_trees trees: `owner` is this lineage, or one it was copied from (through
    /// copies of copies) while the two still had at least cache_trees trees in common.
    [[nodiscard]] bool holds_own_trees(std::uint64_t owner, index_t cache_trees) const {
        if (owner == id_) return true;
        for (const ancestor& a : ancestors_)
            if (a.id == owner) return cache_trees <= a.shared_trees;
        return false;
    }

  private:
    struct ancestor {
        std::uint64_t id;
        index_t shared_trees; ///< how many of its first trees this lineage still shares with it
    };

    /// One counter for every ensemble type: ids never repeat within a process.
    static std::uint64_t next_id() noexcept {
        static std::atomic<std::uint64_t> counter{0};
        return counter.fetch_add(1, std::memory_order_relaxed) + 1;
    }

    std::uint64_t id_;
    index_t trees_ = 0;
    std::vector<ancestor> ancestors_; ///< the nearest first
};

} // namespace gbrl::detail
