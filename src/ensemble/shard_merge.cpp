#include "emff/ensemble/shard_merge.hpp"

#include <fmt/format.h>

#include <optional>

#include "emff/ensemble/journal.hpp"

namespace emff::ensemble {
namespace {

/// The first key of a or b whose value differs, "" when none.
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b) {
  for (const auto& [key, value] : a.items()) {
    if (!b.contains(key) || b[key] != value) return key;
  }
  for (const auto& [key, value] : b.items()) {
    if (!a.contains(key)) return key;
  }
  return "";
}

}  // namespace

MergedShards merge_shard_journals(const std::vector<std::filesystem::path>& journals) {
  if (journals.empty()) throw JournalRefused("no shard journals to merge");
  MergedShards out;
  std::optional<nlohmann::json> run_header;
  std::vector<bool> seen;
  for (const std::filesystem::path& path : journals) {
    JournalContents c = Journal::read(path);
    const nlohmann::json& shard = c.header.contains("shard") ? c.header["shard"] : nlohmann::json();
    if (!shard.is_object() || !shard.contains("index") || !shard.contains("count") || !shard.contains("command") ||
        !shard["index"].is_number_integer() || !shard["count"].is_number_integer() || !shard["command"].is_array() ||
        !c.header.contains("total") || !c.header["total"].is_number_integer()) {
      throw JournalRefused(fmt::format("{} is not the journal of a shard (a run with --shard K/N)", path.string()));
    }
    const long index = shard["index"].get<long>(), count = shard["count"].get<long>();
    const long total = c.header["total"].get<long>();
    if (count != static_cast<long>(journals.size())) {
      throw JournalRefused(fmt::format("{} is shard {} of {}, and {} journal(s) were given: give all {} shards",
                                       path.string(), index, count, journals.size(), count));
    }
    if (index < 1 || index > count || total < 1) {
      throw JournalRefused(fmt::format("{}: shard {} of {} of {} tasks cannot be", path.string(), index, count, total));
    }
    nlohmann::json header = c.header;
    header.erase("shard");
    if (!run_header) {
      run_header = header;
      seen.assign(static_cast<std::size_t>(count), false);
      out.total = total;
      for (const auto& part : shard["command"]) {
        if (!part.is_string())
          throw JournalRefused(fmt::format("{}: its command is not a list of words", path.string()));
        out.command.push_back(part.get<std::string>());
      }
    } else if (const std::string key = first_difference(*run_header, header); !key.empty()) {
      throw JournalRefused(fmt::format("{} is a shard of another run than {} (its {} differs)", path.string(),
                                       journals.front().string(), key));
    }
    if (seen[static_cast<std::size_t>(index - 1)]) {
      throw JournalRefused(fmt::format("shard {} of {} is given twice ({})", index, count, path.string()));
    }
    seen[static_cast<std::size_t>(index - 1)] = true;
    long expected = 0;
    for (long i = index - 1; i < total; i += count) ++expected;
    for (const auto& [task, line] : c.records) {
      if (task < 0 || task >= total || task % count != index - 1) {
        throw JournalRefused(
            fmt::format("{} holds task {}, which is not shard {} of {}'s", path.string(), task, index, count));
      }
      out.records.emplace(task, line);
    }
    if (static_cast<long>(c.records.size()) != expected) {
      throw JournalRefused(
          fmt::format("{}: shard {} of {} is unfinished ({} of its {} tasks); run it again with "
                      "--resume",
                      path.string(), index, count, c.records.size(), expected));
    }
  }
  out.header = std::move(*run_header);
  out.header.erase("total");
  return out;
}

}  // namespace emff::ensemble
