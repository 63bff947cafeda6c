#pragma once
/// Shards of an ensemble run, as a job array runs them (`--shard K/N`; docs/ensembles.md, "On a cluster"): shard K of
/// N runs the tasks whose index is K − 1 modulo N into its own journal, whose header is the run's with
/// "shard": {index K, count N, command}. Merging checks that the N journals are the N shards of one run, each
/// complete, and gives back the run's own journal: the records of every task under the header a single run writes,
/// from which the command writes the outputs it would have written running alone.
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace emff::ensemble {

struct MergedShards {
  nlohmann::json header;                ///< the run's header, as a single run writes it (no shard, no total)
  long total = 0;                       ///< tasks 0 .. total − 1, every one present
  std::map<long, std::string> records;  ///< by index, the lines as the shards wrote them
  std::vector<std::string> command;     ///< the command line the shards ran, without --shard (what merge re-runs)
};

/// Throws JournalRefused naming the journal and what is wrong: not an emff shard journal, shards of different runs
/// (naming the first header key that differs), a shard count other than the number of journals, a shard given twice
/// or missing, a shard unfinished (how many of its tasks it holds) or holding another shard's task.
MergedShards merge_shard_journals(const std::vector<std::filesystem::path>& journals);

}  // namespace emff::ensemble
