#include "core/atomic_file.hpp"
#include "core/error.hpp"

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <sys/stat.h>
#include <unistd.h>

namespace pt {

namespace fs = std::filesystem;

namespace {

std::string temporary_beside(const std::string& path) {
    static std::atomic<unsigned> counter{0};
    const fs::path p(path);
    const std::string name = "." + p.stem().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                             std::to_string(counter.fetch_add(1)) + p.extension().string();
    return (p.parent_path() / name).string();
}

}  // namespace

void write_atomically(const std::string& path, const std::function<void(const std::string& temporary)>& write) {
    const fs::path parent = fs::path(path).parent_path();
    std::error_code ec;
    if (!parent.empty() && !fs::is_directory(parent, ec))
        fail(Status::IO, path + ": cannot write: the folder " + parent.string() + " does not exist");
    const std::string temporary = temporary_beside(path);
    try {
        write(temporary);
        if (std::rename(temporary.c_str(), path.c_str()) != 0)
            fail(Status::IO, path + ": cannot replace it (" + std::strerror(errno) + ")");
    } catch (const Error& e) {
        fs::remove(temporary, ec);
        // The writer's message names the file the caller asked for, not the temporary.
        std::string message = e.what();
        for (size_t at = message.find(temporary); at != std::string::npos; at = message.find(temporary, at + path.size()))
            message.replace(at, temporary.size(), path);
        throw Error(e.status(), message);
    } catch (...) {
        fs::remove(temporary, ec);
        throw;
    }
}

void write_file_atomically(const std::string& path, const void* data, size_t size) {
    write_atomically(path, [&](const std::string& temporary) {
        std::FILE* f = std::fopen(temporary.c_str(), "wb");
        if (!f) fail(Status::IO, path + ": cannot open for writing (" + std::strerror(errno) + ")");
        const size_t written = size ? std::fwrite(data, 1, size, f) : 0;
        const int write_errno = errno;
        const bool closed = std::fclose(f) == 0;
        if (written != size)
            fail(Status::IO, path + ": wrote " + std::to_string(written) + " of " + std::to_string(size) + " bytes (" +
                                 std::strerror(write_errno) + ")");
        if (!closed) fail(Status::IO, path + ": write failed when closing (" + std::strerror(errno) + ")");
    });
}

void append_line(const std::string& path, const std::string& line) {
    const std::string text = line + "\n";
    const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) fail(Status::IO, path + ": cannot be opened for appending (" + std::strerror(errno) + ")");
    struct stat before {};
    const bool sized = ::fstat(fd, &before) == 0;
    size_t done = 0;
    int write_errno = 0;
    while (done < text.size()) {
        const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            write_errno = n < 0 ? errno : ENOSPC;
            break;
        }
        done += static_cast<size_t>(n);
    }
    if (done < text.size() && done > 0 && sized) {
        const int cut = ::ftruncate(fd, before.st_size);  // best effort: the write error is what gets reported
        (void)cut;
    }
    ::close(fd);
    if (done < text.size()) fail(Status::IO, path + ": cannot append a line (" + std::strerror(write_errno) + ")");
}

}  // namespace pt
