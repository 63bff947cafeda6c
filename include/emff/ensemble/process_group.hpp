#pragma once
/// The processes an ensemble runs on: one (emff), or the ranks of an MPI job (emff-mpi under mpirun or srun). The
/// ensemble code knows only this interface; the MPI implementation lives beside emff-mpi's main, so that the library
/// and the ordinary executable never link MPI.
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace emff::ensemble {

/// Computes the record line of one task (a JSON object as text, with its "index").
using TaskFunction = std::function<std::string(long index)>;
/// Receives finished record lines on rank 0, one call at a time.
using RecordSink = std::function<void(const std::string& line)>;

/// Another process of the job failed before the run started (its own message is on its standard error).
class PeerFailure : public std::runtime_error {
 public:
  explicit PeerFailure(const std::string& what) : std::runtime_error(what) {}
};

class ProcessGroup {
 public:
  virtual ~ProcessGroup() = default;
  [[nodiscard]] virtual int rank() const = 0;
  [[nodiscard]] virtual int size() const = 0;
  /// Every rank says whether it is ready to run; true when all are. The first collective of every ensemble: a rank
  /// that fails before it (a scenario file missing on one machine) calls agree(false) on its way out, so that the
  /// others learn of it instead of waiting for it for ever.
  bool agree(bool ok) {
    agreed_ = true;
    return all_ok(ok);
  }
  [[nodiscard]] bool agreed() const { return agreed_; }
  /// Rank 0's list to every rank; nullopt from rank 0 (it refused the run) reaches every rank as nullopt.
  virtual std::optional<std::vector<long>> broadcast(const std::optional<std::vector<long>>& from_rank0) = 0;
  /// Runs `task` over this rank's `share` on `threads` threads. On rank 0 `sink` receives every rank's record lines
  /// as they finish; it returns once every rank is done. The first failure (a task's exception on any rank) is
  /// rethrown on every rank after the others have finished their running tasks (sim::Cancelled stays Cancelled).
  virtual void run(std::span<const long> share, int threads, const TaskFunction& task, const RecordSink& sink) = 0;

 protected:
  virtual bool all_ok(bool ok) = 0;

 private:
  bool agreed_ = false;
};

/// One process: the tasks run on a thread pool, the sink is called under a lock.
std::unique_ptr<ProcessGroup> single_process();

}  // namespace emff::ensemble
