#pragma once
#include <functional>

namespace pt {

// Runs body(begin, end) over [0, count) split into chunks on `threads` threads (0: all
// cores). Exceptions from the body are rethrown on the calling thread.
void parallel_for(int count, int threads, const std::function<void(int begin, int end)>& body);

// Names the calling thread (Linux: at most 15 characters, longer names are cut) so that a
// host's debugger, `top -H` and its own leak checks can tell the plugin's threads apart.
void name_this_thread(const char* name);

}  // namespace pt
