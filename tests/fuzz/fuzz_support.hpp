#pragma once
// Shared by the libFuzzer targets: the pass rule (the library loads the input or throws a
// gbrl::error), a scratch folder per process, and the ensemble types the targets switch between.

#include <gbrl/gbrl.hpp>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <system_error>
#include <unistd.h> // for getpid: one scratch folder per fuzzing process (-jobs, -workers)
#include <vector>

namespace gbrl_fuzz {

using greedy_ensemble = gbrl::ensemble<gbrl::greedy<gbrl::l2>>;
using oblivious_ensemble = gbrl::ensemble<gbrl::oblivious<gbrl::cosine>>;
using bytes_t = std::vector<std::uint8_t>;

/// Runs load(); a gbrl::error is the library rejecting the input cleanly. Anything else escaping is
/// a failure the fuzzer must report, so it aborts with the message (libFuzzer saves the input).
template <class Load> void expect_library_outcome(Load&& load) {
    try {
        load();
    } catch (const gbrl::error&) {
        // rejected with a library error: the promised outcome
    } catch (const std::exception& failure) {
        std::fprintf(stderr, "non-library exception escaped the loader: %s\n", failure.what());
        std::abort();
    } catch (...) {
        std::fprintf(stderr, "an exception of unknown type escaped the loader\n");
        std::abort();
    }
}

/// A folder of this process's own under the temporary folder, removed when the fuzzer exits.
inline const std::filesystem::path& scratch_folder(const char* target) {
    static const std::filesystem::path folder = [&] {
        auto path = std::filesystem::temp_directory_path() /
                    (std::string("gbrl-fuzz-") + target + "-" + std::to_string(static_cast<long>(getpid())));
        std::filesystem::create_directories(path);
        return path;
    }();
    static const bool registered = [] {
        std::atexit([] {
            std::error_code ignored;
            std::filesystem::remove_all(folder, ignored);
        });
        return true;
    }();
    (void)registered;
    return folder;
}

inline void write_bytes(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

inline bytes_t read_bytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// The input's first byte picks how the rest is used; an empty input is the empty file.
struct split_input {
    std::uint8_t mode = 0;
    std::span<const std::uint8_t> rest;
};
inline split_input split(const std::uint8_t* data, std::size_t size) {
    if (size == 0) return {};
    return {data[0], std::span<const std::uint8_t>(data + 1, size - 1)};
}

} // namespace gbrl_fuzz
