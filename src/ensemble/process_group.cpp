#include "emff/ensemble/process_group.hpp"

#include <mutex>

#include "emff/ensemble/parallel_for.hpp"

namespace emff::ensemble {
namespace {

class SingleProcess final : public ProcessGroup {
 public:
  [[nodiscard]] int rank() const override { return 0; }
  [[nodiscard]] int size() const override { return 1; }
  std::optional<std::vector<long>> broadcast(const std::optional<std::vector<long>>& from_rank0) override {
    return from_rank0;
  }
  bool all_ok(bool ok) override { return ok; }
  void run(std::span<const long> share, int threads, const TaskFunction& task, const RecordSink& sink) override {
    std::mutex sink_mutex;
    parallel_for(share, threads, [&](long index) {
      const std::string line = task(index);
      const std::lock_guard<std::mutex> lock(sink_mutex);
      sink(line);
    });
  }
};

}  // namespace

std::unique_ptr<ProcessGroup> single_process() { return std::make_unique<SingleProcess>(); }

}  // namespace emff::ensemble
