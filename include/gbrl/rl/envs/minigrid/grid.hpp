#pragma once
// The grid of cells and the agent's directions, after Minigrid 2.3.1's minigrid/core/grid.py.

#include "gbrl/core/error.hpp"
#include "gbrl/rl/envs/minigrid/world_object.hpp"

#include <algorithm>
#include <array>
#include <cstdint>

namespace gbrl::minigrid {

/// A cell position: x grows to the right, y downwards (Minigrid's (i, j)).
struct position {
    int x = 0;
    int y = 0;

    friend constexpr position operator+(position a, position b) { return {a.x + b.x, a.y + b.y}; }
    friend constexpr bool operator==(position, position) = default;
};

/// Directions: 0 right (+x), 1 down (+y), 2 left, 3 up (Minigrid's DIR_TO_VEC).
inline constexpr int k_directions = 4;
constexpr position direction_vector(int direction) {
    constexpr std::array<position, k_directions> vectors = {{{1, 0}, {0, 1}, {-1, 0}, {0, -1}}};
    return vectors[static_cast<std::size_t>(direction)];
}

/// A width x height grid of cells, at most k_max_size on a side.
///
/// Storage is a fixed array rather than a vector, so an environment holding a grid is a plain value:
/// copying one (the vectorised environment keeps 16-128 of them) allocates nothing. 32 x 32 covers every
/// registered task (FourRooms is the largest at 19 x 19); the array is 6 KiB.
class grid {
  public:
    static constexpr int k_min_size = 3; // Minigrid's Grid asserts width, height >= 3
    static constexpr int k_max_size = 32;

    grid() = default;
    grid(int width, int height) : width_(width), height_(height) {
        detail::require(width >= k_min_size && width <= k_max_size && height >= k_min_size && height <= k_max_size,
                        "minigrid grid: size ", width, " x ", height, " is outside ", k_min_size, "..", k_max_size,
                        " on a side");
    }

    [[nodiscard]] int width() const { return width_; }
    [[nodiscard]] int height() const { return height_; }
    [[nodiscard]] bool contains(position p) const { return p.x >= 0 && p.x < width_ && p.y >= 0 && p.y < height_; }

    /// Unchecked access; callers check contains() where a position may be outside.
    [[nodiscard]] const world_object& operator[](position p) const { return cells_[index(p)]; }
    [[nodiscard]] world_object& operator[](position p) { return cells_[index(p)]; }

    void set(int x, int y, const world_object& object) { cells_[index({x, y})] = object; }

    /// Minigrid's horz_wall/vert_wall: `length` cells of `object` from (x, y); length < 0 runs to the edge.
    void horizontal_wall(int x, int y, int length = -1, world_object object = make_wall()) {
        if (length < 0) length = width_ - x;
        for (int i = 0; i < length; ++i) set(x + i, y, object);
    }
    void vertical_wall(int x, int y, int length = -1, world_object object = make_wall()) {
        if (length < 0) length = height_ - y;
        for (int j = 0; j < length; ++j) set(x, y + j, object);
    }
    /// The outline of a w x h rectangle with top-left corner (x, y).
    void wall_rectangle(int x, int y, int w, int h) {
        horizontal_wall(x, y, w);
        horizontal_wall(x, y + h - 1, w);
        vertical_wall(x, y, h);
        vertical_wall(x + w - 1, y, h);
    }

    friend bool operator==(const grid& a, const grid& b) {
        if (a.width_ != b.width_ || a.height_ != b.height_) return false;
        const auto n = static_cast<std::ptrdiff_t>(a.width_ * a.height_);
        return std::equal(a.cells_.begin(), a.cells_.begin() + n, b.cells_.begin());
    }

  private:
    [[nodiscard]] std::size_t index(position p) const { return static_cast<std::size_t>(p.y * width_ + p.x); }

    int width_ = k_min_size;
    int height_ = k_min_size;
    std::array<world_object, static_cast<std::size_t>(k_max_size* k_max_size)> cells_{};
};

} // namespace gbrl::minigrid
