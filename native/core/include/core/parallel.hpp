#pragma once
#include <functional>

namespace pt {

// Runs body(begin, end) over [0, count) split into chunks on `threads` threads (0: all
// cores). Exceptions from the body are rethrown on the calling thread.
void parallel_for(int count, int threads, const std::function<void(int begin, int end)>& body);

}  // namespace pt
