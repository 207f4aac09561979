#pragma once
// A folder of the test's own under the system's temporary folder, removed with everything in it.
// CTest runs test cases (and the instances of one template test case) as separate processes at the
// same time, so a fixed name would let one test remove or overwrite another's files: the name holds
// the process id, the clock and a counter.

#include <atomic>
#include <chrono>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>

#if defined(__unix__) || defined(__APPLE__)
#include <unistd.h>
#endif

namespace gbrl_test {

/// <temp>/<stem>-<pid>-<clock>-<counter>, not created: a name no other test process uses.
inline std::filesystem::path unique_temp_path(std::string_view stem) {
    static std::atomic<unsigned long long> counter{0};
    std::string name(stem);
#if defined(__unix__) || defined(__APPLE__)
    name += "-" + std::to_string(static_cast<long long>(getpid()));
#endif
    name += "-" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count());
    name += "-" + std::to_string(++counter);
    return std::filesystem::temp_directory_path() / name;
}

class temporary_folder {
  public:
    /// Creates unique_temp_path(stem).
    explicit temporary_folder(std::string_view stem = "gbrl-test") : path_(unique_temp_path(stem)) {
        std::filesystem::create_directories(path_);
    }
    ~temporary_folder() {
        std::error_code ignored;
        std::filesystem::remove_all(path_, ignored);
    }
    temporary_folder(const temporary_folder&) = delete;
    temporary_folder& operator=(const temporary_folder&) = delete;

    /// A path inside the folder (not created).
    [[nodiscard]] std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
    [[nodiscard]] const std::filesystem::path& path() const { return path_; }

  private:
    std::filesystem::path path_;
};

} // namespace gbrl_test
