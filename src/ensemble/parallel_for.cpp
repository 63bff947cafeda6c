#include "emff/ensemble/parallel_for.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <numeric>
#include <thread>
#include <vector>

namespace emff::ensemble {

int default_thread_count() { return std::max(1, static_cast<int>(std::thread::hardware_concurrency())); }

void parallel_for(std::span<const long> indices, int threads, const std::function<void(long)>& task) {
  if (indices.empty()) return;
  const int count = static_cast<int>(
      std::min<std::size_t>(indices.size(), static_cast<std::size_t>(threads > 0 ? threads : default_thread_count())));
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&] {
    while (!stop.load(std::memory_order_relaxed)) {
      const std::size_t k = next.fetch_add(1, std::memory_order_relaxed);
      if (k >= indices.size()) return;
      try {
        task(indices[k]);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
        stop.store(true, std::memory_order_relaxed);
        return;
      }
    }
  };
  if (count == 1) {
    work();  // no thread at all: the caller's stack, the same results
  } else {
    std::vector<std::jthread> pool;
    pool.reserve(static_cast<std::size_t>(count));
    for (int i = 0; i < count; ++i) pool.emplace_back(work);
  }  // the jthreads join here
  if (failure) std::rethrow_exception(failure);
}

std::function<void(std::size_t, const std::function<void(std::size_t)>&)> task_runner(int threads) {
  return [threads](std::size_t count, const std::function<void(std::size_t)>& task) {
    std::vector<long> indices(count);
    std::iota(indices.begin(), indices.end(), 0L);
    parallel_for(indices, threads, [&task](long k) { task(static_cast<std::size_t>(k)); });
  };
}

}  // namespace emff::ensemble
