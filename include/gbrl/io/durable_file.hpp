#pragma once
// Files that are either wholly there or not at all, even when the process is killed or the machine
// loses power: the bytes go to a temporary file in the same folder, are flushed to the disk (fsync),
// and the temporary file is renamed over the final name (atomic on POSIX), after which the folder
// itself is flushed so the rename survives. A failed write removes its temporary file.

#include "gbrl/core/error.hpp"

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <unistd.h>
#define GBRL_HAS_POSIX_FILES 1
#endif

namespace gbrl {

namespace detail {

inline std::string errno_text() { return std::error_code(errno, std::generic_category()).message(); }

/// Flushes a folder's entries (a rename into it) to the disk; a no-op where POSIX is missing.
inline void sync_directory(const std::filesystem::path& folder) {
#if defined(GBRL_HAS_POSIX_FILES)
    const int fd = ::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY);
    require<model_file_error>(fd >= 0, "cannot open folder ", folder.string(), " to flush it: ", errno_text());
    const int status = ::fsync(fd);
    const std::string reason = status != 0 ? errno_text() : std::string();
    ::close(fd);
    require<model_file_error>(status == 0, "cannot flush folder ", folder.string(), ": ", reason);
#else
    (void)folder;
#endif
}

/// Writes bytes to path and flushes them to the disk (no rename).
inline void write_and_sync(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
#if defined(GBRL_HAS_POSIX_FILES)
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    require<model_file_error>(fd >= 0, "cannot write ", path.string(), ": ", errno_text());
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            const std::string reason = errno_text();
            ::close(fd);
            throw model_file_error(concat("writing ", path.string(), " failed: ", reason));
        }
        done += static_cast<std::size_t>(n);
    }
    const bool synced = ::fsync(fd) == 0;
    const std::string reason = synced ? std::string() : errno_text();
    const bool closed = ::close(fd) == 0;
    require<model_file_error>(synced && closed, "flushing ", path.string(), " to the disk failed: ", reason);
#else
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    require<model_file_error>(out.good(), "cannot write ", path.string());
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    require<model_file_error>(out.good(), "writing ", path.string(), " failed");
#endif
}

} // namespace detail

/// Replaces path by bytes atomically and durably (see the top of this file), calling before_rename()
/// once the temporary file is on the disk. Throws model_file_error naming the file on failure, leaving
/// the previous content of path and no temporary file behind.
template <class BeforeRename>
void replace_file_durably(const std::filesystem::path& path, std::span<const std::uint8_t> bytes,
                          BeforeRename&& before_rename) {
    std::filesystem::path temporary = path;
    temporary += ".tmp";
    try {
        detail::write_and_sync(temporary, bytes);
        before_rename();
        std::error_code failure;
        std::filesystem::rename(temporary, path, failure);
        detail::require<model_file_error>(!failure, "cannot rename ", temporary.string(), " to ", path.string(), ": ",
                                          failure.message());
    } catch (...) {
        std::error_code ignored;
        std::filesystem::remove(temporary, ignored);
        throw;
    }
    detail::sync_directory(path.parent_path());
}

inline void write_file_durably(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
    replace_file_durably(path, bytes, [] {});
}

inline void write_file_durably(const std::filesystem::path& path, std::string_view text) {
    write_file_durably(path, std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

/// A whole file's bytes; model_file_error naming the file when it cannot be read.
inline std::vector<std::uint8_t> read_file_bytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    detail::require<model_file_error>(in.good(), "cannot open ", path.string());
    try { // reading a folder, say, throws from inside the stream buffer
        return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    } catch (const std::ios_base::failure& failure) {
        throw model_file_error(detail::concat("cannot read ", path.string(), ": ", failure.what()));
    }
}

} // namespace gbrl

#undef GBRL_HAS_POSIX_FILES
