#pragma once
// The agent's 7 x 7 egocentric view, as Minigrid 2.3.1's gen_obs computes it (minigrid_env.py:
// gen_obs_grid, grid.py: slice, rotate_left, process_vis, encode).
//
// Minigrid slices the grid around the agent, rotates the slice dir + 1 times so that the agent looks
// "up" from the middle of the bottom row, (3, 6), and then walks the rotated slice row by row to find
// the visible cells. We skip building the rotated grid: view cell (i, j) lies at
//     agent + forward * (6 - j) + right * (i - 3)
// in the world (get_view_coords inverted), with cells outside the grid seen as walls, as slice() pads.

#include "gbrl/rl/envs/minigrid/grid.hpp"
#include "gbrl/rl/envs/minigrid/tasks.hpp"
#include "gbrl/rl/envs/minigrid/vocabulary.hpp"
#include "gbrl/rl/envs/minigrid/world_object.hpp"

#include <array>
#include <cstdint>

namespace gbrl::minigrid {

/// Minigrid's obs["image"]: image[i][j] = (object, color, state) of view cell (i, j).
using view_image = std::array<std::array<encoded_cell, k_view_size>, k_view_size>;

/// Writes the code of view cell (i, j) to codes[i * 7 + j].
///
/// - cells outside the grid are walls (Grid.slice);
/// - without see_through_walls, a cell is visible only when process_vis reaches it from the agent:
///   light spreads row by row away from the agent (j from 6 down to 0), sideways along a row and
///   diagonally forward, and stops at walls and doors that are not open; hidden cells are "unseen";
/// - the agent's own cell shows what it carries, or an empty cell (gen_obs_grid), whatever lies under it.
inline void observe_view(const grid& cells, position agent, int direction, const world_object& carrying,
                         bool see_through_walls, std::int32_t* codes) {
    constexpr int n = k_view_size;
    const position forward = direction_vector(direction);
    const position right = {-forward.y, forward.x};
    std::array<std::array<world_object, n>, n> view; // view[i][j]
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            const position p = {agent.x + forward.x * (n - 1 - j) + right.x * (i - n / 2),
                                agent.y + forward.y * (n - 1 - j) + right.y * (i - n / 2)};
            view[i][j] = cells.contains(p) ? cells[p] : make_wall();
        }

    std::array<std::array<bool, n>, n> visible{}; // visible[i][j]
    if (see_through_walls) {
        for (auto& column : visible) column.fill(true);
    } else {
        // process_vis, with its order of visits: what a row reveals depends on the cells of that row
        // revealed earlier in the same sweep.
        visible[n / 2][n - 1] = true;
        for (int j = n - 1; j >= 0; --j) {
            for (int i = 0; i < n - 1; ++i) {
                if (!visible[i][j] || !see_behind(view[i][j])) continue;
                visible[i + 1][j] = true;
                if (j > 0) visible[i + 1][j - 1] = visible[i][j - 1] = true;
            }
            for (int i = n - 1; i > 0; --i) {
                if (!visible[i][j] || !see_behind(view[i][j])) continue;
                visible[i - 1][j] = true;
                if (j > 0) visible[i - 1][j - 1] = visible[i][j - 1] = true;
            }
        }
    }
    view[n / 2][n - 1] = carrying; // an empty world_object when nothing is carried

    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) codes[i * n + j] = visible[i][j] ? cell_code(view[i][j]) : k_unseen_code;
}

/// The image of view codes (the first 49 observation codes).
inline view_image image_of(const std::int32_t* codes) {
    view_image image{};
    for (int i = 0; i < k_view_size; ++i)
        for (int j = 0; j < k_view_size; ++j) image[i][j] = decode_cell(codes[i * k_view_size + j]);
    return image;
}

} // namespace gbrl::minigrid
