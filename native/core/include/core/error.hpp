#pragma once
// The one exception type of the native stages. The C ABI turns it into a pt_status and a
// message; nothing else crosses the ABI.
#include <stdexcept>
#include <string>

namespace pt {

enum class Status {
    Ok = 0,
    InvalidArgument = 1,
    IO = 2,
    Format = 3,
    BufferTooSmall = 4,
    NotFound = 5,
    Cancelled = 6,
    Internal = 7,
};

class Error : public std::runtime_error {
public:
    Error(Status status, const std::string& message) : std::runtime_error(message), status_(status) {}
    Status status() const { return status_; }

private:
    Status status_;
};

[[noreturn]] inline void fail(Status status, const std::string& message) { throw Error(status, message); }

inline void require(bool condition, const std::string& message) {
    if (!condition) fail(Status::InvalidArgument, message);
}

}  // namespace pt
