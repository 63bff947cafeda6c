#include "emff/ensemble/ensemble_run.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "emff/ensemble/parallel_for.hpp"

namespace emff::ensemble {
namespace {

using Clock = std::chrono::steady_clock;

/// "  samples  37/100 [#######.............]  12 s, ETA 21 s" on stderr, redrawn in place at most ten times a second.
class ProgressLine {
 public:
  ProgressLine(bool enabled, std::string label, long total, long done)
      : enabled_(enabled), label_(std::move(label)), total_(total), done_(done), resumed_(done) {
    draw(true);
  }
  void tick() {
    ++done_;
    draw(done_ == total_);
  }
  void finish() {
    if (enabled_ && drawn_) std::fputc('\n', stderr);
    drawn_ = false;
  }

 private:
  void draw(bool force) {
    if (!enabled_) return;
    const auto now = Clock::now();
    if (!force && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const long computed = done_ - resumed_;
    const std::string eta =
        computed > 0
            ? fmt::format("ETA {:.0f} s", elapsed / static_cast<double>(computed) * static_cast<double>(total_ - done_))
            : std::string("ETA --");
    constexpr int kWidth = 30;
    const int filled = total_ > 0 ? static_cast<int>(kWidth * done_ / total_) : kWidth;
    fmt::print(stderr, "\r  {} {}/{} [{}{}] {:.0f} s, {}   ", label_, done_, total_, std::string(filled, '#'),
               std::string(kWidth - filled, '.'), elapsed, eta);
    std::fflush(stderr);
    drawn_ = true;
  }

  bool enabled_;
  std::string label_;
  long total_, done_, resumed_;
  bool drawn_ = false;
  Clock::time_point start_ = Clock::now(), last_ = Clock::now() - std::chrono::seconds(1);
};

}  // namespace

std::vector<nlohmann::json> run_ensemble(ProcessGroup& group, const EnsembleRunOptions& options,
                                         const std::function<nlohmann::json(long)>& task,
                                         EnsembleRunStatistics* statistics) {
  const auto start = Clock::now();
  if (!group.agree(true)) {
    throw PeerFailure("another process of the MPI job failed before the run started; its message is on its stderr");
  }
  const bool root = group.rank() == 0;
  std::unique_ptr<Journal> journal;
  std::optional<std::vector<long>> pending;
  std::exception_ptr refused;
  long resumed = 0;
  if (root) {
    try {
      journal = std::make_unique<Journal>(options.journal, options.header, options.total, options.mode);
      pending.emplace();
      for (long i = 0; i < options.total; ++i) {
        if (options.shard.holds(i) && !journal->resumed().count(i)) pending->push_back(i);
      }
      resumed = static_cast<long>(journal->resumed().size());
    } catch (...) {
      refused = std::current_exception();
    }
  }
  pending = group.broadcast(pending);
  if (refused) std::rethrow_exception(refused);
  if (!pending) throw std::runtime_error("rank 0 refused the run; its message is on its standard error");

  std::vector<long> share;
  for (std::size_t j = 0; j < pending->size(); ++j) {
    if (static_cast<int>(j % static_cast<std::size_t>(group.size())) == group.rank()) share.push_back((*pending)[j]);
  }
  ProgressLine progress(root && options.progress && ::isatty(STDERR_FILENO) == 1, options.label, options.total,
                        resumed);
  try {
    group.run(
        share, options.threads,
        [&task](long index) {
          nlohmann::json record = task(index);
          record["index"] = index;
          return record.dump();
        },
        [&](const std::string& line) {
          journal->append(line);
          progress.tick();
        });
  } catch (...) {
    progress.finish();
    throw;
  }
  progress.finish();
  if (statistics != nullptr) {
    statistics->resumed = resumed;
    statistics->computed = static_cast<long>(pending->size());
    statistics->ranks = group.size();
    statistics->threads = options.threads > 0 ? options.threads : default_thread_count();
    statistics->wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  }
  if (!root || options.shard.count > 1) return {};
  const std::map<long, std::string> lines = Journal::read_records(options.journal, options.header);
  std::vector<nlohmann::json> records;
  records.reserve(lines.size());
  for (long i = 0; i < options.total; ++i) {
    const auto it = lines.find(i);
    if (it == lines.end())
      throw std::runtime_error(fmt::format("the journal {} lacks task {}", options.journal.string(), i));
    records.push_back(nlohmann::json::parse(it->second));
  }
  return records;
}

}  // namespace emff::ensemble
