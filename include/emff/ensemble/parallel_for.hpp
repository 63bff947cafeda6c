#pragma once
/// A fixed pool of threads over a list of independent tasks. Each task is taken exactly once, in list order, by
/// whichever thread is free (an atomic counter: long and short runs balance themselves). A task's result must not
/// depend on which thread ran it; emff's runs share nothing mutable, so the ensemble's numbers are the same for any
/// thread count.
#include <cstddef>
#include <functional>
#include <span>

namespace emff::ensemble {

/// The number of threads `--threads 0` means: std::thread::hardware_concurrency(), at least 1.
int default_thread_count();

/// Runs task(indices[k]) for every k on min(threads, indices.size()) threads (threads <= 0: all cores). The first
/// exception a task throws stops the hand-out of further tasks; the tasks already running finish, and that exception
/// is rethrown here once every thread has joined.
void parallel_for(std::span<const long> indices, int threads, const std::function<void(long)>& task);

/// parallel_for as a batch runner for the boundary scans (sim::TaskRunner): task(k) for k < count on `threads`
/// threads (<= 0: all cores).
std::function<void(std::size_t, const std::function<void(std::size_t)>&)> task_runner(int threads);

}  // namespace emff::ensemble
