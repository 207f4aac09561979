#pragma once
// A small, fully specified random generator. std::mt19937 is specified too, but the standard
// distributions are not, so results would differ between standard libraries; everything random in
// gbrl goes through this type and the helpers below.

#include <cstdint>
#include <limits>
#include <span>
#include <utility>

namespace gbrl {

/// xoshiro256** (Blackman and Vigna, 2018), seeded through splitmix64.
class rng {
  public:
    using result_type = std::uint64_t;

    explicit rng(std::uint64_t seed = 0) { reseed(seed); }

    void reseed(std::uint64_t seed) {
        for (auto& word : state_) {
            seed += 0x9E3779B97F4A7C15ull;
            std::uint64_t z = seed;
            z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
            z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
            word = z ^ (z >> 31);
        }
    }

    static constexpr result_type min() { return 0; }
    static constexpr result_type max() { return std::numeric_limits<result_type>::max(); }

    result_type operator()() {
        const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
        const std::uint64_t t = state_[1] << 17;
        state_[2] ^= state_[0];
        state_[3] ^= state_[1];
        state_[1] ^= state_[2];
        state_[0] ^= state_[3];
        state_[2] ^= t;
        state_[3] = rotl(state_[3], 45);
        return result;
    }

    /// Uniform double in [0, 1) from the top 53 bits.
    double uniform() { return static_cast<double>((*this)() >> 11) * 0x1.0p-53; }

    /// Uniform integer in [0, n), n > 0, without modulo bias (rejects the top partial range).
    std::uint64_t below(std::uint64_t n) {
        const std::uint64_t reject_below = (0 - n) % n; // 2^64 mod n
        for (;;) {
            const std::uint64_t r = (*this)();
            if (r >= reject_below) return r % n;
        }
    }

    /// The four state words, for checkpoints.
    [[nodiscard]] const std::uint64_t (&state() const)[4] { return state_; }
    void set_state(const std::uint64_t (&words)[4]) {
        for (int i = 0; i < 4; ++i) state_[i] = words[i];
    }

  private:
    static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    std::uint64_t state_[4]{};
};

/// Fisher-Yates shuffle with gbrl::rng, identical on every platform.
template <class T> void shuffle(std::span<T> values, rng& random) {
    for (std::size_t i = values.size(); i > 1; --i) {
        const auto j = static_cast<std::size_t>(random.below(i));
        std::swap(values[i - 1], values[j]);
    }
}

} // namespace gbrl
