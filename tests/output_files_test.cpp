// How outputs are written (io.h: WriteTextAtomic, OutputBatch; docs/security.md): streams and
// devices written through and never replaced, temporaries that no planted link can redirect, and
// sets of files replaced together or not at all.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "rabrl/io.h"
#include "test_util.h"

namespace rabrl {
namespace {
namespace fs = std::filesystem;

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

std::vector<std::string> Entries(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

TEST(OutputFiles, AFifoIsWrittenThroughNotReplaced) {
  const std::string dir = test::TempDir("out_fifo");
  const std::string fifo = dir + "/pipe";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string got;
  std::thread reader([&] { got = Slurp(fifo); });
  io::WriteTextAtomic(fifo, "through the pipe\n");
  reader.join();
  EXPECT_EQ(got, "through the pipe\n");
  struct stat st {};
  ASSERT_EQ(::stat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  EXPECT_EQ(Entries(dir), std::vector<std::string>{"pipe"});  // no temporary left
}

TEST(OutputFiles, ACharacterDeviceIsWrittenThroughNotReplaced) {
  // A null device of our own (as /dev/null is 1, 3), so that a failure cannot touch the system's.
  const std::string dir = test::TempDir("out_chr");
  const std::string dev = dir + "/null";
  if (::mknod(dev.c_str(), S_IFCHR | 0666, makedev(1, 3)) != 0)
    GTEST_SKIP() << "mknod needs root (CI runs as root)";
  io::WriteTextAtomic(dev, "discarded");
  struct stat st {};
  ASSERT_EQ(::stat(dev.c_str(), &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  EXPECT_EQ(Entries(dir), std::vector<std::string>{"null"});
}

TEST(OutputFiles, ADirectoryIsRefused) {
  const std::string dir = test::TempDir("out_dir");
  fs::create_directories(dir + "/d");
  EXPECT_NE(test::ErrorOf([&] { io::WriteTextAtomic(dir + "/d", "x"); }).find("is a directory"),
            std::string::npos);
  EXPECT_TRUE(fs::is_directory(dir + "/d"));
}

TEST(OutputFiles, APlantedLinkAtTheOldTemporaryNameIsNotFollowed) {
  const std::string dir = test::TempDir("out_link");
  const std::string victim = dir + "/victim", out = dir + "/model.json";
  std::ofstream(victim) << "precious";
  // The names a predictable scheme would use: <final>.tmp.<pid> (this pid, and the next ones).
  for (int d = 0; d < 4; ++d)
    fs::create_symlink(victim, out + ".tmp." + std::to_string(::getpid() + d));
  io::WriteTextAtomic(out, "new contents");
  EXPECT_EQ(Slurp(victim), "precious");
  EXPECT_EQ(Slurp(out), "new contents");
  for (const auto& e : Entries(dir)) EXPECT_EQ(e.find(".model.json.tmp"), std::string::npos) << e;
}

TEST(OutputFiles, NewFilesGetTheUmasksMode) {
  const std::string dir = test::TempDir("out_mode");
  const mode_t old = ::umask(027);
  io::WriteTextAtomic(dir + "/f", "x");
  ::umask(old);
  struct stat st {};
  ASSERT_EQ(::stat((dir + "/f").c_str(), &st), 0);
  // open(0666) under umask 027 gives 0640 (mkstemp alone would leave 0600).
  EXPECT_EQ(st.st_mode & 0777, 0640u);
}

TEST(OutputFiles, AnUncommittedBatchLeavesThePreviousFilesAndNoNewFolder) {
  const std::string dir = test::TempDir("out_batch");
  std::ofstream(dir + "/a") << "old a";
  {
    io::OutputBatch batch;
    io::WriteTextAtomic(dir + "/a", "new a");
    io::WriteTextAtomic(dir + "/sub/deeper/b", "new b");
    EXPECT_EQ(Slurp(dir + "/a"), "old a");  // nothing in place before Commit
    // No Commit: an error before the end of a command.
  }
  EXPECT_EQ(Slurp(dir + "/a"), "old a");
  EXPECT_EQ(Entries(dir), std::vector<std::string>{"a"});  // temporaries and sub/ removed
}

TEST(OutputFiles, ACommittedBatchReplacesEveryFileAndNestedBatchesJoinIt) {
  const std::string dir = test::TempDir("out_commit");
  std::ofstream(dir + "/a") << "old a";
  {
    io::OutputBatch outer;
    io::WriteTextAtomic(dir + "/a", "new a");
    {
      io::OutputBatch inner;  // e.g. WriteMap's own batch inside a command's
      io::WriteTextAtomic(dir + "/m/b", "new b");
      inner.Commit();  // joins the outer one: nothing yet
    }
    EXPECT_FALSE(fs::exists(dir + "/m/b"));
    outer.Commit();
  }
  EXPECT_EQ(Slurp(dir + "/a"), "new a");
  EXPECT_EQ(Slurp(dir + "/m/b"), "new b");
  EXPECT_EQ(Entries(dir), (std::vector<std::string>{"a", "m"}));
}

}  // namespace rabrl
