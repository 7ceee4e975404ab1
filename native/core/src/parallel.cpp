#include "core/parallel.hpp"

#include <pthread.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace pt {

void parallel_for(int count, int threads, const std::function<void(int, int)>& body) {
    if (count <= 0) return;
    int n = threads > 0 ? threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    n = std::min(n, count);
    if (n == 1) {
        body(0, count);
        return;
    }
    // Small chunks taken from a shared counter keep both cores busy when rows differ in cost.
    const int chunk = std::max(1, count / (n * 8));
    std::atomic<int> next{0};
    std::exception_ptr error;
    std::mutex error_mutex;
    auto worker = [&] {
        for (;;) {
            const int begin = next.fetch_add(chunk);
            if (begin >= count) return;
            try {
                body(begin, std::min(count, begin + chunk));
            } catch (...) {
                std::lock_guard<std::mutex> lock(error_mutex);
                if (!error) error = std::current_exception();
                next = count;
            }
        }
    };
    std::vector<std::thread> pool;
    for (int i = 1; i < n; ++i) pool.emplace_back(worker);
    worker();
    for (auto& t : pool) t.join();
    if (error) std::rethrow_exception(error);
}

void name_this_thread(const char* name) {
    char cut[16] = {};
    for (int i = 0; i < 15 && name[i]; ++i) cut[i] = name[i];
    pthread_setname_np(pthread_self(), cut);  // a name is a courtesy: its failure changes nothing
}

}  // namespace pt
