// The blocked descriptor matcher against its one-dot-at-a-time reference,
// and COLMAP's rules (ratio test, distance limit, cross-check) on
// descriptors whose true correspondences are known.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <set>

#include "base/error.h"
#include "reconstruction/descriptor_matching.h"

namespace aeroscan::reconstruction {
namespace {

// A RootSIFT-like byte vector: non-negative, unit length scaled by 512,
// truncated to bytes as COLMAP stores it.
std::vector<std::uint8_t> Quantise(const std::vector<double>& v) {
  double norm = 0;
  for (double x : v) norm += x * x;
  norm = std::sqrt(norm);
  std::vector<std::uint8_t> out(v.size());
  for (size_t k = 0; k < v.size(); ++k)
    out[k] = static_cast<std::uint8_t>(std::min(255.0, 512.0 * v[k] / norm));
  return out;
}

std::vector<double> RandomVector(std::mt19937& rng) {
  std::gamma_distribution<double> g(0.6, 1.0);  // sparse-ish, like SIFT bins
  std::vector<double> v(128);
  for (double& x : v) x = g(rng);
  return v;
}

// b holds a noisy copy of each of the first `shared` rows of a (row i of a
// at b's row perm[i]) and unrelated rows besides.
struct Sets {
  Descriptors a, b;
  std::vector<int> truth;  // a row → its b row, -1 when it has none
};

Sets MakeSets(int a_count, int b_count, int shared, double noise, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, noise);
  Sets s;
  s.a.count = a_count;
  s.b.count = b_count;
  s.b.data.assign(static_cast<size_t>(b_count) * 128, 0);
  std::vector<int> perm(b_count);
  for (int j = 0; j < b_count; ++j) perm[j] = j;
  std::shuffle(perm.begin(), perm.end(), rng);
  s.truth.assign(a_count, -1);
  std::vector<bool> used(b_count, false);
  for (int i = 0; i < a_count; ++i) {
    const std::vector<double> v = RandomVector(rng);
    const auto q = Quantise(v);
    s.a.data.insert(s.a.data.end(), q.begin(), q.end());
    if (i < shared) {
      std::vector<double> w = v;
      for (double& x : w) x = std::max(0.0, x + n(rng));
      const auto qb = Quantise(w);
      std::copy(qb.begin(), qb.end(), s.b.data.begin() + static_cast<long>(perm[i]) * 128);
      s.truth[i] = perm[i];
      used[perm[i]] = true;
    }
  }
  for (int j = 0; j < b_count; ++j) {
    if (used[j]) continue;
    const auto q = Quantise(RandomVector(rng));
    std::copy(q.begin(), q.end(), s.b.data.begin() + static_cast<long>(j) * 128);
  }
  return s;
}

TEST(DescriptorMatching, BlockedKernelEqualsTheReferenceOnEveryShape) {
  // Row counts around the tile (6) and column counts around the panel (16)
  // and the cached block of panels (256).
  const int shapes[][3] = {{1, 1, 1},     {5, 17, 3},    {6, 16, 6},      {7, 15, 5},
                           {13, 300, 11}, {300, 13, 13}, {257, 513, 200}, {600, 700, 400}};
  unsigned seed = 1;
  int kernels_run = 0;
  for (const DescriptorKernel kernel :
       {DescriptorKernel::kAvx512, DescriptorKernel::kAvx2, DescriptorKernel::kSse2}) {
    if (!DescriptorKernelSupported(kernel)) continue;
    ++kernels_run;
    for (const auto& shape : shapes) {
      const Sets s = MakeSets(shape[0], shape[1], shape[2], 0.15, seed++);
      for (const bool cross_check : {true, false}) {
        DescriptorMatchOptions options;
        options.cross_check = cross_check;
        options.kernel = kernel;
        const auto fast = MatchDescriptors(s.a, s.b, options);
        const auto reference = MatchDescriptorsReference(s.a, s.b, options);
        EXPECT_EQ(fast, reference) << shape[0] << " x " << shape[1] << ", cross-check "
                                   << cross_check << ", kernel " << DescriptorKernelName(kernel);
        EXPECT_FALSE(reference.empty());
      }
    }
  }
  EXPECT_GE(kernels_run, 1);  // SSE2 is always there
}

TEST(DescriptorMatching, FindsTheTrueCorrespondencesAndRejectsUnrelatedRows) {
  const Sets s = MakeSets(1000, 1200, 600, 0.1, 42);
  const auto matches = MatchDescriptors(s.a, s.b, DescriptorMatchOptions());
  int right = 0, wrong = 0;
  for (const auto& [i, j] : matches) (s.truth[i] == static_cast<int>(j) ? right : wrong)++;
  EXPECT_GE(right, 570) << "of 600 shared";
  EXPECT_LE(wrong, 5);
  // A stricter ratio keeps fewer; the cross-check never adds any.
  DescriptorMatchOptions strict;
  strict.max_ratio = 0.3;
  EXPECT_LT(MatchDescriptors(s.a, s.b, strict).size(), matches.size());
  DescriptorMatchOptions one_way;
  one_way.cross_check = false;
  EXPECT_GE(MatchDescriptors(s.a, s.b, one_way).size(), matches.size());
}

TEST(DescriptorMatching, IdenticalRowsFailTheRatioTestAsInColmap) {
  // Two equal candidates: the nearest is no nearer than the second.
  Sets s = MakeSets(1, 2, 1, 0.0, 7);
  std::copy(s.b.data.begin(), s.b.data.begin() + 128, s.b.data.begin() + 128);
  std::copy(s.a.data.begin(), s.a.data.begin() + 128, s.b.data.begin());
  std::copy(s.a.data.begin(), s.a.data.begin() + 128, s.b.data.begin() + 128);
  EXPECT_TRUE(MatchDescriptors(s.a, s.b, DescriptorMatchOptions()).empty());
  EXPECT_TRUE(MatchDescriptorsReference(s.a, s.b, DescriptorMatchOptions()).empty());
}

TEST(DescriptorMatching, BadOptionsAndDescriptorsAreRefused) {
  DescriptorMatchOptions options;
  options.max_ratio = 1.5;
  Descriptors a;
  EXPECT_THROW(MatchDescriptors(a, a, options), BadInputError);
  a.count = 2;
  a.data.assign(100, 0);
  EXPECT_THROW(MatchDescriptors(a, a, DescriptorMatchOptions()), BadInputError);
}

// Runs one SQL statement with a blob bound to its first '?' (when given).
void Sql(sqlite3* db, const std::string& sql, const std::vector<std::uint8_t>* blob = nullptr) {
  sqlite3_stmt* st = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &st, nullptr), SQLITE_OK)
      << sql << ": " << sqlite3_errmsg(db);
  if (blob) sqlite3_bind_blob(st, 1, blob->data(), static_cast<int>(blob->size()), SQLITE_STATIC);
  EXPECT_EQ(sqlite3_step(st), SQLITE_DONE) << sql << ": " << sqlite3_errmsg(db);
  sqlite3_finalize(st);
}

// The matches COLMAP would read for a pair: (feature of the smaller image
// id, feature of the larger).
std::vector<FeatureMatch> StoredMatches(sqlite3* db, std::int64_t id1, std::int64_t id2) {
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db, "SELECT rows, cols, data FROM matches WHERE pair_id = ?", -1, &st,
                     nullptr);
  sqlite3_bind_int64(st, 1, id1 * 2147483647LL + id2);
  std::vector<FeatureMatch> out;
  if (sqlite3_step(st) == SQLITE_ROW) {
    EXPECT_EQ(sqlite3_column_int(st, 1), 2);
    const int rows = sqlite3_column_int(st, 0);
    std::vector<std::uint32_t> data(static_cast<size_t>(rows) * 2);
    if (rows > 0) std::memcpy(data.data(), sqlite3_column_blob(st, 2), data.size() * 4);
    for (int r = 0; r < rows; ++r) out.emplace_back(data[2 * r], data[2 * r + 1]);
  }
  sqlite3_finalize(st);
  return out;
}

TEST(DescriptorMatching, DatabasePairsAreWrittenWhereColmapReadsThem) {
  if (std::system("command -v colmap >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "colmap is not installed (scripts/install_deps.sh installs it)";
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("aeroscan_descriptor_db_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "database.db").string();
  ASSERT_EQ(
      std::system(("colmap database_creator --database_path " + path + " >/dev/null 2>&1").c_str()),
      0);
  const Sets ab = MakeSets(300, 350, 200, 0.1, 3);
  const Sets ac = MakeSets(300, 280, 150, 0.1, 4);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  Sql(db, "INSERT INTO cameras VALUES (1, 1, 640, 480, NULL, 0)");
  const std::pair<const char*, const Descriptors*> images[] = {
      {"a.png", &ab.a}, {"b.png", &ab.b}, {"c.png", &ac.b}};
  for (int id = 1; id <= 3; ++id) {
    Sql(db, "INSERT INTO images (image_id, name, camera_id) VALUES (" + std::to_string(id) + ", '" +
                images[id - 1].first + "', 1)");
    // Photo a's descriptors differ per pair; c's set was made against ac.a.
    const Descriptors& d = id == 1 ? ab.a : *images[id - 1].second;
    Sql(db,
        "INSERT INTO descriptors VALUES (" + std::to_string(id) + ", " + std::to_string(d.count) +
            ", 128, ?)",
        &d.data);
  }
  sqlite3_close(db);
  // c against a: listed with the larger id first, and given twice.
  const DescriptorMatchSummary summary = MatchDatabasePairs(
      path, {{"a.png", "b.png"}, {"c.png", "a.png"}, {"a.png", "c.png"}}, DescriptorMatchOptions());
  EXPECT_EQ(summary.pairs, 2);
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  const auto stored_ab = StoredMatches(db, 1, 2);
  EXPECT_EQ(stored_ab, MatchDescriptors(ab.a, ab.b, DescriptorMatchOptions()));
  EXPECT_GE(stored_ab.size(), 190u);
  // Rows of the (a, c) pair are (feature in a, feature in c), whichever
  // way the pair was listed.
  auto expected_ac = MatchDescriptors(ac.b, ab.a, DescriptorMatchOptions());
  for (auto& [c, a] : expected_ac) std::swap(c, a);
  std::sort(expected_ac.begin(), expected_ac.end());
  auto stored_ac = StoredMatches(db, 1, 3);
  std::sort(stored_ac.begin(), stored_ac.end());
  EXPECT_EQ(stored_ac, expected_ac);
  EXPECT_EQ(summary.matches, static_cast<long>(stored_ab.size() + stored_ac.size()));
  sqlite3_close(db);
  EXPECT_THROW(MatchDatabasePairs(path, {{"a.png", "z.png"}}, DescriptorMatchOptions()),
               BadInputError);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace aeroscan::reconstruction
