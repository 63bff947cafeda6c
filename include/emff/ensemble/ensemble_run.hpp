#pragma once
/// Running an ensemble: N independent tasks (ROA points, sweep values, Monte Carlo samples), each giving one JSON
/// record. The tasks not yet in the journal are split round-robin across the process group's ranks and each rank's
/// share over its threads; every record goes to the journal the moment it is finished; a progress line on stderr
/// shows the count and an ETA. The records come back sorted by index, read from the journal itself, so that a
/// threaded, an MPI and a resumed run return the same bytes.
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "emff/ensemble/journal.hpp"
#include "emff/ensemble/process_group.hpp"

namespace emff::ensemble {

/// One of `count` shards of a run: the tasks whose index is `index` modulo `count` (index 0 .. count − 1), as a job
/// array runs them, each shard into its own journal (merge_shard_journals combines them).
struct Shard {
  long index = 0;
  long count = 1;
  [[nodiscard]] bool holds(long task) const { return task % count == index; }
  [[nodiscard]] bool whole() const { return count == 1 && index == 0; }
};

struct EnsembleRunOptions {
  std::filesystem::path journal;  ///< the JSON Lines journal
  nlohmann::json header;          ///< what names the run (the scenario as run, the command's options)
  long total = 0;                 ///< tasks 0 .. total-1
  Journal::Mode mode = Journal::Mode::kNew;
  int threads = 0;              ///< per rank; 0: all cores
  bool progress = true;         ///< the progress line (only when stderr is a terminal)
  std::string label = "tasks";  ///< "samples", "points", "values"
  /// Only this shard's tasks; a run of one shard of several returns no records (its journal is merged later).
  Shard shard;
};

/// What the run did, for the text output (not part of the records).
struct EnsembleRunStatistics {
  long resumed = 0;   ///< records already in the journal
  long computed = 0;  ///< records computed now, over all ranks
  int ranks = 1;
  int threads = 1;
  double wall_time_s = 0.0;
};

/// Runs the tasks; `task(index)` returns the record (without "index"). On rank 0 returns every record by index
/// (empty on the other ranks). Exceptions: the journal's (JournalRefused, io::OutputError) on every rank; a task's
/// first exception, rethrown after the running tasks have finished and been journalled.
std::vector<nlohmann::json> run_ensemble(ProcessGroup& group, const EnsembleRunOptions& options,
                                         const std::function<nlohmann::json(long)>& task,
                                         EnsembleRunStatistics* statistics = nullptr);

}  // namespace emff::ensemble
