// The report folder: emff replaces only what it made, in one atomic exchange.
#include "emff/io/report_folder.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "emff/io/output_error.hpp"

namespace emff::io {
namespace {

namespace fs = std::filesystem;

class ReportFolderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("emff_report_folder_test_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  static void write(const fs::path& p, const std::string& text) {
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
  }
  static std::string read(const fs::path& p) {
    std::ifstream f(p);
    return {std::istreambuf_iterator<char>(f), {}};
  }
  fs::path root_;
};

TEST_F(ReportFolderTest, ANewFolderAppearsOnlyOnCommitWithTheMarker) {
  const fs::path target = root_ / "paper";
  {
    ReportFolder folder(target);
    write(folder.staging() / "summary.json", "{}");
    EXPECT_FALSE(fs::exists(target)) << "nothing at the target before commit";
    folder.commit();
  }
  EXPECT_EQ(read(target / "summary.json"), "{}");
  EXPECT_TRUE(fs::is_regular_file(target / kReportMarker));
  EXPECT_EQ(std::distance(fs::directory_iterator(root_), fs::directory_iterator()), 1) << "no staging left";
}

TEST_F(ReportFolderTest, AnAbandonedRunLeavesTheOldReportAndNoStaging) {
  const fs::path target = root_ / "paper";
  {
    ReportFolder first(target);
    write(first.staging() / "summary.json", "old");
    first.commit();
  }
  {
    ReportFolder second(target);  // an exception or Ctrl-C before commit
    write(second.staging() / "summary.json", "new");
  }
  EXPECT_EQ(read(target / "summary.json"), "old");
  EXPECT_EQ(std::distance(fs::directory_iterator(root_), fs::directory_iterator()), 1);
}

TEST_F(ReportFolderTest, ACommitReplacesTheOldReportWhole) {
  const fs::path target = root_ / "paper";
  {
    ReportFolder first(target);
    write(first.staging() / "data" / "old_only.csv", "x");
    first.commit();
  }
  ReportFolder second(target);
  write(second.staging() / "summary.json", "new");
  second.commit();
  EXPECT_EQ(read(target / "summary.json"), "new");
  EXPECT_FALSE(fs::exists(target / "data" / "old_only.csv"));
}

TEST_F(ReportFolderTest, WhatEmffDidNotMakeIsRefusedAndKept) {
  write(root_ / "user" / "thesis.tex", "mine");
  write(root_ / "file.txt", "mine");
  fs::create_directory_symlink(root_ / "user", root_ / "link");
  for (const char* name : {"user", "file.txt", "link"}) {
    EXPECT_THROW(ReportFolder folder(root_ / name), std::invalid_argument) << name;
  }
  EXPECT_EQ(read(root_ / "user" / "thesis.tex"), "mine");
  EXPECT_EQ(read(root_ / "file.txt"), "mine");
  EXPECT_THROW(ReportFolder folder(root_ / "."), std::invalid_argument);
  EXPECT_THROW(ReportFolder folder(root_ / ".."), std::invalid_argument);
  EXPECT_EQ(std::distance(fs::directory_iterator(root_), fs::directory_iterator()), 3);
}

TEST_F(ReportFolderTest, AFolderThatTurnsForeignBeforeCommitIsNotReplaced) {
  const fs::path target = root_ / "paper";
  ReportFolder folder(target);
  write(target / "thesis.tex", "written by the user while emff ran");
  EXPECT_THROW(folder.commit(), std::invalid_argument);
  EXPECT_EQ(read(target / "thesis.tex"), "written by the user while emff ran");
}

TEST_F(ReportFolderTest, AStagingNameAlreadyTakenIsSkippedNotRemovedOrFollowed) {
  // What sits at this process's staging name (a folder of someone else's, a symbolic link to one) is not emff's.
  const fs::path target = root_ / "paper";
  const std::string pid = std::to_string(::getpid());
  write(root_ / ("." + std::string("paper.tmp-") + pid) / "notes.txt", "mine");
  write(root_ / "elsewhere" / "keep.txt", "mine too");
  fs::create_directory_symlink(root_ / "elsewhere", root_ / (".paper.tmp-" + pid + "-1"));
  {
    ReportFolder folder(target);
    EXPECT_EQ(folder.staging().filename().string(), ".paper.tmp-" + pid + "-2");
    write(folder.staging() / "summary.json", "{}");
    folder.commit();
  }
  EXPECT_EQ(read(root_ / (".paper.tmp-" + pid) / "notes.txt"), "mine");
  EXPECT_EQ(read(root_ / "elsewhere" / "keep.txt"), "mine too");
  EXPECT_TRUE(fs::is_symlink(root_ / (".paper.tmp-" + pid + "-1")));
  EXPECT_EQ(read(target / "summary.json"), "{}");
}

TEST_F(ReportFolderTest, AnExchangeThatSwapsOutAnotherFolderIsUndone) {
  // The race the check before commit cannot see: between the check and the exchange, another process moves the
  // checked report away and puts a user's folder in its place. The exchange must swap it back, untouched.
  const fs::path target = root_ / "paper", staging = root_ / ".paper.tmp-1";
  write(target / kReportMarker, "");
  struct stat st {};
  ASSERT_EQ(::lstat(target.c_str(), &st), 0);
  const FolderIdentity checked{static_cast<unsigned long long>(st.st_dev), static_cast<unsigned long long>(st.st_ino)};
  fs::rename(target, root_ / "moved-away");
  write(target / "thesis.tex", "the user's");
  write(staging / "summary.json", "{}");
  EXPECT_THROW(exchange_checked(staging, target, checked), OutputError);
  EXPECT_EQ(read(target / "thesis.tex"), "the user's");
  EXPECT_EQ(read(staging / "summary.json"), "{}");
  // The same exchange with the identity of what really is there goes through.
  ASSERT_EQ(::lstat(target.c_str(), &st), 0);
  exchange_checked(staging, target,
                   {static_cast<unsigned long long>(st.st_dev), static_cast<unsigned long long>(st.st_ino)});
  EXPECT_EQ(read(target / "summary.json"), "{}");
  EXPECT_EQ(read(staging / "thesis.tex"), "the user's");
}

TEST_F(ReportFolderTest, AnAbandonedRunRemovesOnlyTheStagingFolderItMade) {
  // Something else at the staging name when the run ends (another process's folder, or a user's folder that an
  // exchange could not put back): the destructor leaves it alone.
  const fs::path target = root_ / "paper";
  fs::path staging;
  {
    ReportFolder folder(target);
    staging = folder.staging();
    fs::rename(staging, root_ / "emff-staging-moved");
    write(staging / "thesis.tex", "the user's");
  }
  EXPECT_EQ(read(staging / "thesis.tex"), "the user's");
  EXPECT_FALSE(fs::exists(target));
}

}  // namespace
}  // namespace emff::io
