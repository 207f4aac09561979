#pragma once
// The codes of GBRL's categorical MiniGrid observation (as the reference implementation encodes it):
// each of the 49 view cells is the string "object,color,state", then the direction and the mission.
// Steps produce integer codes into fixed vocabularies, so no string is built or hashed per step; the
// strings exist once, for the trainer's category dictionary, for display and for the parity test.

#include "gbrl/rl/envs/minigrid/world_object.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace gbrl::minigrid {

/// Every (object, color, state) triple has a code: object-major, then color, then state, so code order
/// follows Minigrid's indices. 11 x 6 x 3 = 198 codes; most never occur, but a closed vocabulary must
/// hold everything the environment could report.
inline constexpr int k_cell_codes = k_object_kinds * k_colors * k_door_states;

constexpr std::int32_t cell_code(object_kind kind, color_id color, door_state state) {
    return (static_cast<std::int32_t>(kind) * k_colors + static_cast<std::int32_t>(color)) * k_door_states +
           static_cast<std::int32_t>(state);
}

/// The observed triple of a cell code (Minigrid's image[i][j]).
struct encoded_cell {
    std::uint8_t object = 0;
    std::uint8_t color = 0;
    std::uint8_t state = 0;
    friend constexpr bool operator==(const encoded_cell&, const encoded_cell&) = default;
};

constexpr encoded_cell decode_cell(std::int32_t code) {
    return {static_cast<std::uint8_t>(code / (k_colors * k_door_states)),
            static_cast<std::uint8_t>(code / k_door_states % k_colors),
            static_cast<std::uint8_t>(code % k_door_states)};
}

/// The code of a seen cell: Minigrid's encode(), where an empty cell is (empty, red, open) and only doors
/// carry a state.
constexpr std::int32_t cell_code(const world_object& object) {
    if (object.kind == object_kind::empty) return cell_code(object_kind::empty, color_id::red, door_state::open);
    return cell_code(object.kind, object.color, object.state);
}
inline constexpr std::int32_t k_unseen_code = cell_code(object_kind::unseen, color_id::red, door_state::open);

/// "door,yellow,locked": the string of a cell code.
inline std::string cell_string(std::int32_t code) {
    const encoded_cell cell = decode_cell(code);
    std::string text(k_object_names[cell.object]);
    text += ',';
    text += k_color_names[cell.color];
    text += ',';
    text += k_state_names[cell.state];
    return text;
}

/// The cell vocabulary in code order.
inline std::vector<std::string> cell_vocabulary() {
    std::vector<std::string> words;
    words.reserve(k_cell_codes);
    for (std::int32_t code = 0; code < k_cell_codes; ++code) words.push_back(cell_string(code));
    return words;
}

/// The direction vocabulary: str(direction), code = direction.
inline std::vector<std::string> direction_vocabulary() { return {"0", "1", "2", "3"}; }

} // namespace gbrl::minigrid
