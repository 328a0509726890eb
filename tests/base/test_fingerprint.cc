#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "base/error.h"
#include "base/fingerprint.h"

namespace aeroscan {
namespace {

namespace fs = std::filesystem;

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

TEST(Fingerprint, IsStableAndTellsDelimitedPartsApart) {
  EXPECT_EQ(Fingerprint().Add("abc").Hex(), Fingerprint().Add("abc").Hex());
  EXPECT_EQ(Fingerprint().Add("abc").Hex().size(), 32u);
  EXPECT_NE(Fingerprint().Add("ab").Add("c").Hex(), Fingerprint().Add("a").Add("bc").Hex());
  EXPECT_NE(Fingerprint().Add("ab").Hex(), Fingerprint().Add(std::string("ab\0", 3)).Hex());
  EXPECT_NE(Fingerprint().Add(0.3).Hex(), Fingerprint().Add(0.1 + 0.2).Hex());
  EXPECT_NE(Fingerprint().Add(1).Hex(), Fingerprint().Add(2).Hex());
  EXPECT_NE(Fingerprint().Hex(), Fingerprint().Add("").Hex());
  // Records written by an earlier build must still match: the value is
  // pinned, so a change to the hash is a deliberate one.
  EXPECT_EQ(Fingerprint().Add("aeroscan").Add(42).Add(1.5).Hex(),
            "e0b01214e6eeee70043fdaff23e1cc92");
}

TEST(Fingerprint, OneFlippedBitAnywhereInALongInputChangesIt) {
  std::string data(100'003, 'x');
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<char>(i * 131 + 7);
  const std::string base = Fingerprint().Add(data).Hex();
  for (std::size_t at :
       {std::size_t{0}, std::size_t{7}, std::size_t{8}, std::size_t{50'000}, data.size() - 1}) {
    std::string flipped = data;
    flipped[at] ^= 0x10;
    EXPECT_NE(Fingerprint().Add(flipped).Hex(), base) << "bit flipped at byte " << at;
  }
}

TEST(Fingerprint, TreesByNameAndContentAndMissingFilesAreErrors) {
  const fs::path dir = fs::path(testing::TempDir()) / "fingerprint_tree";
  fs::remove_all(dir);
  const std::string missing = Fingerprint().AddTree((dir / "a").string()).Hex();
  fs::create_directories(dir / "a");
  const std::string empty = Fingerprint().AddTree((dir / "a").string()).Hex();
  EXPECT_NE(missing, empty);
  WriteText(dir / "a" / "x.txt", "one");
  WriteText(dir / "a" / "sub" / "y.txt", "two");
  const std::string tree = Fingerprint().AddTree((dir / "a").string()).Hex();
  // The same files made in another order, in another folder: the same.
  WriteText(dir / "b" / "sub" / "y.txt", "two");
  WriteText(dir / "b" / "x.txt", "one");
  EXPECT_EQ(Fingerprint().AddTree((dir / "b").string()).Hex(), tree);
  WriteText(dir / "b" / "x.txt", "One");
  EXPECT_NE(Fingerprint().AddTree((dir / "b").string()).Hex(), tree);
  fs::rename(dir / "a" / "x.txt", dir / "a" / "z.txt");
  EXPECT_NE(Fingerprint().AddTree((dir / "a").string()).Hex(), tree);
  // A file's fingerprint is its contents alone, not its name.
  WriteText(dir / "c.txt", "one");
  EXPECT_EQ(Fingerprint().AddFile((dir / "a" / "z.txt").string()).Hex(),
            Fingerprint().AddFile((dir / "c.txt").string()).Hex());
  EXPECT_THROW(Fingerprint().AddFile((dir / "none.txt").string()), IoError);
}

TEST(Fingerprint, TheProgramsOwnIsItsFilesAndTheSameEachCall) {
  EXPECT_EQ(&ProgramFingerprint(), &ProgramFingerprint());  // computed once
  EXPECT_EQ(ProgramFingerprint(), Fingerprint().AddFile("/proc/self/exe").Hex());
}

}  // namespace
}  // namespace aeroscan
