#pragma once
// 64-bit FNV-1a: a model file stores it over the CBOR bytes of its "model" object, so a flipped byte
// anywhere in the content (a digit of a leaf value, say) is caught even where the file still parses.

#include <cstdint>
#include <span>

namespace gbrl::detail {

inline std::uint64_t fnv1a64(std::span<const std::uint8_t> bytes) {
    std::uint64_t hash = 0xCBF29CE484222325ull;
    for (const std::uint8_t byte : bytes) {
        hash ^= byte;
        hash *= 0x100000001B3ull;
    }
    return hash;
}

} // namespace gbrl::detail
