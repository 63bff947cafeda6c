// The journal keeps every finished record, continues only the run that wrote it, and never replaces a file emff did
// not write.
#include "emff/ensemble/journal.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "emff/ensemble/ensemble_run.hpp"

namespace emff::ensemble {
namespace {

namespace fs = std::filesystem;

class JournalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("emff_journal_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  static std::string read(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  fs::path dir_;
  nlohmann::json header_ = {{"kind", "test"}, {"samples", 3}};
};

TEST_F(JournalTest, ResumeKeepsFinishedRecordsAndDropsACutLine) {
  const fs::path path = dir_ / "j.jsonl";
  {
    Journal j(path, header_, 3, Journal::Mode::kNew);
    j.append(R"({"index":0,"x":1.5})");
    j.append(R"({"index":2,"x":2.5})");
  }
  std::ofstream(path, std::ios::app) << R"({"index":1,"x":)";  // a kill in the middle of a write
  Journal resumed(path, header_, 3, Journal::Mode::kResume);
  ASSERT_EQ(resumed.resumed().size(), 2u);
  EXPECT_EQ(resumed.resumed().at(2), R"({"index":2,"x":2.5})");
  resumed.append(R"({"index":1,"x":3.5})");
  const auto records = Journal::read_records(path, header_);
  ASSERT_EQ(records.size(), 3u);
  EXPECT_EQ(records.at(1), R"({"index":1,"x":3.5})");
}

TEST_F(JournalTest, AnUnfinishedRunIsUnfinishedByItsOwnTotalNotTheNewOnes) {
  const fs::path path = dir_ / "j.jsonl";
  {
    Journal j(path, header_, 10, Journal::Mode::kNew);
    for (int i = 0; i < 5; ++i) j.append(nlohmann::json{{"index", i}}.dump());
  }
  nlohmann::json smaller = header_;
  smaller["samples"] = 3;
  EXPECT_THROW(Journal(path, smaller, 3, Journal::Mode::kNew), JournalRefused);  // 5 of 10 done: not complete
  EXPECT_EQ(Journal::read_records(path, header_).size(), 5u);
}

TEST_F(JournalTest, AForeignCompleteLineIsSkippedNotAReasonToDropLaterRecords) {
  const fs::path path = dir_ / "j.jsonl";
  {
    Journal j(path, header_, 3, Journal::Mode::kNew);
    j.append(R"({"index":0})");
  }
  std::ofstream(path, std::ios::app) << "garbage\n"
                                     << R"({"index":2})"
                                     << "\n";
  Journal resumed(path, header_, 3, Journal::Mode::kResume);
  EXPECT_EQ(resumed.resumed().size(), 2u);
  EXPECT_TRUE(resumed.resumed().count(2));
}

TEST_F(JournalTest, AnotherRunsJournalIsNotContinued) {
  const fs::path path = dir_ / "j.jsonl";
  { Journal j(path, header_, 3, Journal::Mode::kNew); }
  nlohmann::json other = header_;
  other["samples"] = 4;
  try {
    Journal j(path, other, 4, Journal::Mode::kResume);
    FAIL() << "resumed another run's journal";
  } catch (const JournalRefused& e) {
    EXPECT_NE(std::string(e.what()).find("samples"), std::string::npos) << e.what();
  }
}

TEST_F(JournalTest, AFileEmffDidNotWriteIsNeverReplaced) {
  const fs::path path = dir_ / "j.jsonl";
  std::ofstream(path) << "my notes\n";
  for (auto mode : {Journal::Mode::kNew, Journal::Mode::kFresh, Journal::Mode::kResume}) {
    EXPECT_THROW(Journal(path, header_, 3, mode), JournalRefused);
  }
  EXPECT_EQ(read(path), "my notes\n");
}

TEST_F(JournalTest, AnUnfinishedRunIsKeptUnlessFreshIsAsked) {
  const fs::path path = dir_ / "j.jsonl";
  {
    Journal j(path, header_, 3, Journal::Mode::kNew);
    j.append(R"({"index":0})");
  }
  EXPECT_THROW(Journal(path, header_, 3, Journal::Mode::kNew), JournalRefused);
  { Journal j(path, header_, 3, Journal::Mode::kFresh); }
  EXPECT_TRUE(Journal::read_records(path, header_).empty());
}

TEST_F(JournalTest, RunEnsembleGivesTheSameRecordsForAnyThreadCountAndAfterResume) {
  auto task = [](long i) { return nlohmann::json{{"square", static_cast<double>(i) * 0.1 * static_cast<double>(i)}}; };
  auto run = [&](const fs::path& path, int threads, Journal::Mode mode) {
    EnsembleRunOptions o;
    o.journal = path;
    o.header = header_;
    o.total = 50;
    o.threads = threads;
    o.mode = mode;
    o.progress = false;
    auto group = single_process();
    return run_ensemble(*group, o, task);
  };
  const auto one = run(dir_ / "a.jsonl", 1, Journal::Mode::kNew);
  const auto two = run(dir_ / "b.jsonl", 2, Journal::Mode::kNew);
  EXPECT_EQ(one, two);
  {
    Journal partial(dir_ / "c.jsonl", header_, 50, Journal::Mode::kNew);
    for (long i = 0; i < 50; i += 3) {
      nlohmann::json r = task(i);
      r["index"] = i;
      partial.append(r.dump());
    }
  }
  EXPECT_EQ(run(dir_ / "c.jsonl", 2, Journal::Mode::kResume), one);
  ASSERT_EQ(one.size(), 50u);
  EXPECT_EQ(one[7]["index"], 7);
}

}  // namespace
}  // namespace emff::ensemble
