#pragma once
// Where the recorded reference data of a parity test lives, and the rule for a folder that is missing:
// one a variable names must exist (the test fails), the default one may be absent (the test is skipped,
// and CTest says so). Catch2 v2 cannot skip a test case, so such tests carry a hidden tag, run as their
// own CTest entry with SKIP_RETURN_CODE 77 (tests/CMakeLists.txt), and end the process with 77.

#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

namespace gbrl_test {

/// CTest's skip code for the reference tests (SKIP_RETURN_CODE in tests/CMakeLists.txt).
inline constexpr int k_skip_return_code = 77;

struct reference_folder {
    std::filesystem::path path;
    /// Named by the variable (it must exist), or the default (it may be missing).
    bool named = false;
};

/// $variable when set and not empty; else <root>/<name>, where <root> is $GBRL_REFERENCE_DEFAULT_ROOT when
/// set (to check the missing-default rule on a machine that has the data), else the repository's
/// tests/data, found from this file's path (tests/rl/envs/ below the checkout) or, failing that, as
/// tests/data below the working directory (a run from the repository root).
inline reference_folder find_reference_folder(const char* variable, const char* name) {
    namespace fs = std::filesystem;
    if (const char* dir = std::getenv(variable); dir != nullptr && *dir != '\0') return {dir, true};
    if (const char* root = std::getenv("GBRL_REFERENCE_DEFAULT_ROOT"); root != nullptr && *root != '\0')
        return {fs::path(root) / name, false};
    const fs::path tail = fs::path("tests") / "data" / name;
    fs::path source(__FILE__);
    if (source.is_relative()) source = fs::current_path() / source;
    const fs::path from_source = source.parent_path().parent_path().parent_path().parent_path() / tail;
    if (fs::is_directory(from_source)) return {from_source.lexically_normal(), false};
    const fs::path from_cwd = fs::current_path() / tail;
    if (fs::is_directory(from_cwd)) return {from_cwd.lexically_normal(), false};
    return {from_source.lexically_normal(), false};
}

/// The folder of a reference test. A missing default folder prints why and ends the process with the
/// skip code (never a pass); a missing folder that the variable names fails the test.
inline std::filesystem::path require_reference_folder(const char* variable, const char* name, const char* what) {
    const reference_folder folder = find_reference_folder(variable, name);
    if (!folder.named && !std::filesystem::is_directory(folder.path)) {
        std::cout << what << ": SKIPPED, no reference folder at " << folder.path.string() << " (set " << variable
                  << " to check it)" << std::endl;
        std::fflush(stdout);
        std::exit(k_skip_return_code);
    }
    INFO("reference folder: " << folder.path.string() << (folder.named ? std::string(" (from ") + variable + ")" : ""));
    REQUIRE(std::filesystem::is_directory(folder.path));
    return folder.path;
}

} // namespace gbrl_test
