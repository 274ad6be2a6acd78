#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "stereobs/core/error.h"
#include "stereobs/core/test_support.h"
#include "stereobs/io/atomic_file.h"
#include "stereobs/io/output_directory.h"

namespace stereobs::io {
namespace {

namespace fs = std::filesystem;
using stereobs::testing::ErrorOf;

fs::path Fresh(const std::string& name) {
  const fs::path dir = fs::path(STEREOBS_TEST_TMP) / "output" / name;
  fs::remove_all(dir);
  fs::remove_all(dir.parent_path() / ("." + name + ".stereobs-new"));
  fs::create_directories(dir.parent_path());
  return dir;
}

std::string Read(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

size_t Entries(const fs::path& dir) {
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(AtomicFile, the_final_name_appears_only_at_commit) {
  const fs::path dir = Fresh("atomic");
  fs::create_directories(dir);
  {
    AtomicFile f((dir / "a.txt").string());
    f.Write("hello");
    EXPECT_FALSE(fs::exists(dir / "a.txt"));
    EXPECT_EQ(Entries(dir), 1u);  // the temporary file
    f.Commit();
  }
  EXPECT_EQ(Read(dir / "a.txt"), "hello");
  EXPECT_EQ(Entries(dir), 1u);
}

TEST(AtomicFile, an_uncommitted_file_leaves_nothing_and_the_old_file_stays) {
  const fs::path dir = Fresh("uncommitted");
  fs::create_directories(dir);
  WriteTextFile((dir / "a.txt").string(), "old");
  {
    AtomicFile f((dir / "a.txt").string());
    f.Write("new but unfinished");
  }
  EXPECT_EQ(Read(dir / "a.txt"), "old");
  EXPECT_EQ(Entries(dir), 1u);
  EXPECT_NE(ErrorOf([&] {
              WriteAtomically((dir / "b.txt").string(),
                              [](const std::string&) { throw Error("the writer failed"); });
            }).find("the writer failed"),
            std::string::npos);
  EXPECT_EQ(Entries(dir), 1u);
}

TEST(AtomicFile, a_missing_directory_is_an_error_naming_the_file) {
  const std::string path = (Fresh("missing") / "a.txt").string();
  EXPECT_NE(ErrorOf([&] { WriteTextFile(path, "x"); }).find(path), std::string::npos);
}

TEST(OutputDirectory, a_second_open_is_refused_while_the_first_holds_it) {
  const fs::path dir = Fresh("held");
  OutputDirectory first = OutputDirectory::Open(dir.string(), false);
  const std::string message = ErrorOf([&] { OutputDirectory::Open(dir.string(), true); });
  EXPECT_NE(message.find("in use by another stereobs run (process"), std::string::npos) << message;
}

TEST(DirectoryLock, is_refused_while_a_run_holds_the_directory_and_granted_after) {
  const fs::path dir = Fresh("report");
  {
    OutputDirectory run = OutputDirectory::Open(dir.string(), false);
    EXPECT_NE(ErrorOf([&] { DirectoryLock::Acquire(dir); }).find("in use by another stereobs run"),
              std::string::npos);
  }
  const DirectoryLock lock = DirectoryLock::Acquire(dir);
  EXPECT_NE(ErrorOf([&] { OutputDirectory::Open(dir.string(), true); }).find("in use"),
            std::string::npos);
}

TEST(OutputDirectory, force_builds_beside_and_swaps_at_commit) {
  const fs::path dir = Fresh("swap");
  {
    OutputDirectory out = OutputDirectory::Open(dir.string(), false);
    EXPECT_FALSE(out.staged());
    WriteTextFile((out.path() / "results.json").string(), "old");
    out.Commit();
  }
  EXPECT_NE(ErrorOf([&] { OutputDirectory::Open(dir.string(), false); }).find("already holds"),
            std::string::npos);
  {
    OutputDirectory out = OutputDirectory::Open(dir.string(), true);
    ASSERT_TRUE(out.staged());
    WriteTextFile((out.path() / "results.json").string(), "new");
    EXPECT_EQ(Read(dir / "results.json"), "old");  // until the commit
  }
  // Not committed: the old output stays, the partial new one waits beside it.
  EXPECT_EQ(Read(dir / "results.json"), "old");
  {
    OutputDirectory out = OutputDirectory::Open(dir.string(), true);
    WriteTextFile((out.path() / "results.json").string(), "newer");
    out.Commit();
    EXPECT_EQ(out.path(), out.final_path());
  }
  EXPECT_EQ(Read(dir / "results.json"), "newer");
  EXPECT_FALSE(fs::exists(dir.parent_path() / ".swap.stereobs-new"));
}

TEST(OutputDirectory, force_refuses_a_directory_stereobs_did_not_write) {
  const fs::path dir = Fresh("foreign");
  fs::create_directories(dir);
  WriteTextFile((dir / "notes.txt").string(), "mine");
  EXPECT_NE(ErrorOf([&] { OutputDirectory::Open(dir.string(), true); }).find("did not write"),
            std::string::npos);
  EXPECT_EQ(Read(dir / "notes.txt"), "mine");
}

}  // namespace
}  // namespace stereobs::io
