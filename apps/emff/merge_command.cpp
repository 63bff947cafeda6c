// `emff merge`: the shards of an ensemble run (`--shard K/N`, as a job array runs them) into the outputs the run would
// have written on its own, byte for byte. The N journals are checked to be the N shards of one run, each complete
// (ensemble/shard_merge.hpp); their records become the run's own journal; then the command the shards ran (recorded
// in their headers, without --shard) runs again with --resume, so that every output comes from the one code path
// that writes it, with every task taken from the journal and none computed.
#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"
#include "emff/ensemble/journal.hpp"
#include "emff/ensemble/shard_merge.hpp"
#include "emff/io/atomic_file.hpp"
#include "ensemble_support.hpp"

namespace emff::cli {
namespace {

/// The folder the command writes into: its last --out, else the command's default (docs/ensembles.md).
std::filesystem::path output_folder(const std::vector<std::string>& command) {
  std::string out = "out/" + command.front();
  for (std::size_t i = 1; i < command.size(); ++i) {
    if (command[i] == "--out" && i + 1 < command.size()) out = command[i + 1];
    if (command[i].rfind("--out=", 0) == 0) out = command[i].substr(6);
  }
  return out;
}

void merge(const std::vector<std::string>& journal_paths) {
  const std::vector<std::filesystem::path> journals(journal_paths.begin(), journal_paths.end());
  const ensemble::MergedShards merged = ensemble::merge_shard_journals(journals);
  const std::vector<std::string>& command = merged.command;
  if (command.empty() || (command.front() != "roa" && command.front() != "sweep" && command.front() != "montecarlo")) {
    throw ensemble::JournalRefused(
        fmt::format("{} records no roa, sweep or montecarlo command to merge", journals.front().string()));
  }
  // The outputs go where the command wrote its journals, and nowhere a journal's text could name: every shard's
  // journal must be in the command's --out.
  const std::filesystem::path out = output_folder(command);
  std::error_code ec;
  for (const std::filesystem::path& j : journals) {
    const std::filesystem::path folder = j.parent_path().empty() ? std::filesystem::path(".") : j.parent_path();
    if (!std::filesystem::equivalent(folder, out, ec)) {
      throw ensemble::JournalRefused(fmt::format(
          "{} is not in the folder its command writes to ({}): put the shards' journals there, or run emff merge "
          "from the folder the shards ran in",
          j.string(), out.string()));
    }
  }
  // <stem>.shard-K-of-N.journal.jsonl → <stem>.journal.jsonl, beside them.
  const std::string name = journals.front().filename().string();
  const std::size_t shard_part = name.rfind(".shard-");
  if (shard_part == std::string::npos) {
    throw ensemble::JournalRefused(fmt::format("{}: not named <stem>.shard-K-of-N.journal.jsonl", name));
  }
  const std::filesystem::path journal = out / (name.substr(0, shard_part) + ".journal.jsonl");
  if (std::filesystem::exists(std::filesystem::symlink_status(journal, ec))) {
    (void)ensemble::Journal::read(journal);  // refuses a file that is not an emff journal: it is never replaced
  }
  io::write_file_atomically(journal, ensemble::Journal::text(merged.header, merged.total, merged.records));

  // The command again, on the merged journal: argv as words (no shell), its own parser and checks.
  std::vector<std::string> arguments = {"emff"};
  arguments.insert(arguments.end(), command.begin(), command.end());
  arguments.emplace_back("--resume");
  std::vector<char*> argv;
  for (std::string& a : arguments) argv.push_back(a.data());
  CLI::App app{"emff merge: the merged run", "emff"};
  app.require_subcommand(1);
  register_ensembles(app);
  set_merging(true);
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (...) {
    set_merging(false);
    throw;
  }
  set_merging(false);
}

}  // namespace

void register_merge(CLI::App& app) {
  auto journals = std::make_shared<std::vector<std::string>>();
  CLI::App* cmd = app.add_subcommand(
      "merge",
      "Combine the journals of the N shards of an ensemble run (roa, sweep or montecarlo with --shard K/N) into the "
      "outputs the run writes on its own, the same bytes; run it where the shards ran (the command's scenario path "
      "and --out are its own)");
  cmd->add_option("journals", *journals, "The shards' journals, <out>/<stem>.shard-K-of-N.journal.jsonl, all N")
      ->required();
  cmd->callback([journals] { merge(*journals); });
}

}  // namespace emff::cli
