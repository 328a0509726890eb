#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "base/atomic_file.h"
#include "base/error.h"

namespace aeroscan {
namespace {

namespace fs = std::filesystem;

std::string Read(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class AtomicFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("aeroscan_atomic_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  // Everything in the folder but `keep`: a temporary left behind shows here.
  int OtherFiles(const fs::path& keep) const {
    int n = 0;
    for (const auto& e : fs::directory_iterator(dir_)) n += e.path() != keep;
    return n;
  }
  fs::path dir_;
};

TEST_F(AtomicFile, WritesTheContentAndCreatesTheFolder) {
  const fs::path path = dir_ / "sub" / "plan.json";
  WriteFileAtomically(path.string(), [](std::ostream& out) { out << "{\"ok\": true}"; });
  EXPECT_EQ(Read(path), "{\"ok\": true}");
  EXPECT_EQ(std::distance(fs::directory_iterator(path.parent_path()), fs::directory_iterator()), 1);
}

TEST_F(AtomicFile, AFailingWriterLeavesTheOldFileAndNoTemporary) {
  const fs::path path = dir_ / "plan.json";
  WriteFileAtomically(path.string(), [](std::ostream& out) { out << "old"; });
  EXPECT_THROW(WriteFileAtomically(path.string(),
                                   [](std::ostream& out) {
                                     out << "half of the new";
                                     throw BadInputError("stopped halfway");
                                   }),
               BadInputError);
  EXPECT_EQ(Read(path), "old");
  EXPECT_EQ(OtherFiles(path), 0);
}

TEST_F(AtomicFile, AWriterByNameKeepsTheExtensionAndMustWriteSomething) {
  const fs::path path = dir_ / "photo.jpg";
  fs::create_directories(dir_);
  std::string seen;
  WriteFileAtomicallyByName(path.string(), [&](const std::string& temp) {
    seen = temp;
    std::ofstream(temp) << "jpeg";
  });
  EXPECT_EQ(fs::path(seen).extension(), ".jpg");
  EXPECT_EQ(Read(path), "jpeg");
  EXPECT_THROW(WriteFileAtomicallyByName((dir_ / "none.png").string(), [](const std::string&) {}),
               IoError);
  EXPECT_FALSE(fs::exists(dir_ / "none.png"));
}

TEST_F(AtomicFile, AFolderWhereAFileIsRefusedWithItsName) {
  fs::create_directories(dir_);
  std::ofstream(dir_ / "taken") << "x";
  try {
    MakeDirectories((dir_ / "taken").string());
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("taken"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace aeroscan
