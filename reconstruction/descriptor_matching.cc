#include "reconstruction/descriptor_matching.h"

#include <omp.h>
#include <sqlite3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <set>

#include "base/error.h"
#include "base/option_check.h"

namespace aeroscan::reconstruction {
namespace {

constexpr int kDim = 128;         // SIFT descriptor length
constexpr int kLanes = 16;        // columns of b in one packed panel
constexpr int kRows = 6;          // rows of a in one register tile
constexpr int kBlockPanels = 16;  // panels (256 columns, 128 kB) kept in cache at once
// COLMAP stores RootSIFT vectors scaled by 512 as bytes.
constexpr double kDotToCosine = 1.0 / (512.0 * 512.0);

// Best and second-best dot product of one descriptor, and the index of the
// best (-1: none above 0). Strictly larger wins, so the first index keeps a
// tie and the tie becomes the second best, as in COLMAP.
struct Top2 {
  float best = 0, second = 0;
  int index = -1;
  void Add(float value, int at) {
    if (value > best) {
      second = best;
      best = value;
      index = at;
    } else if (value > second) {
      second = value;
    }
  }
};

// b's descriptors as float panels of kLanes columns: panel p, component k,
// lane j holds b[(p·kLanes + j)·kDim + k]; columns past the end are zero.
std::vector<float> PackPanels(const Descriptors& b) {
  const int panels = (b.count + kLanes - 1) / kLanes;
  std::vector<float> packed(static_cast<size_t>(panels) * kDim * kLanes, 0.0f);
  for (int column = 0; column < b.count; ++column) {
    const int p = column / kLanes, j = column % kLanes;
    for (int k = 0; k < kDim; ++k)
      packed[(static_cast<size_t>(p) * kDim + k) * kLanes + j] =
          b.data[static_cast<size_t>(column) * kDim + k];
  }
  return packed;
}

// Lane-wise best two of a panel's kLanes columns (or of one row against
// them), and the index of the best.
struct LaneTop2 {
  float best[kLanes], second[kLanes];
  int index[kLanes];
};

LaneTop2 EmptyLanes() {
  LaneTop2 t;
  for (int j = 0; j < kLanes; ++j) t.best[j] = t.second[j] = 0, t.index[j] = -1;
  return t;
}

// W floats in one register: 16 (AVX-512), 8 (AVX2) or 4 (SSE2); a panel is
// kLanes / W of them side by side.
template <int W>
struct Lanes {
  typedef float F __attribute__((vector_size(4 * W)));
  typedef int I __attribute__((vector_size(4 * W)));
};

template <typename V>
__attribute__((always_inline)) inline V Load(const void* p) {
  V v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

template <typename V>
__attribute__((always_inline)) inline void Store(void* p, V v) {
  std::memcpy(p, &v, sizeof v);
}

// Folds W values (and the index of each) into lanes [at, at + W) of t.
template <int W>
__attribute__((always_inline)) inline void AddLanes(LaneTop2& t, int at, typename Lanes<W>::F value,
                                                    typename Lanes<W>::I index) {
  using F = typename Lanes<W>::F;
  using I = typename Lanes<W>::I;
  const F best = Load<F>(t.best + at), second = Load<F>(t.second + at);
  const I larger = value > best;
  Store(t.second + at, larger ? best : (value > second ? value : second));
  Store(t.best + at, larger ? value : best);
  Store(t.index + at, larger ? index : Load<I>(t.index + at));
}

// Every dot product of rows [row_begin, row_end) of a (as floats, kDim per
// row, from row 0 of the block) with the panels [panel_begin, panel_end):
// each row's lane-wise best two fold into row_top, each column's into
// columns (one LaneTop2 per panel). A tile of kRows rows and W columns
// keeps its sums in kRows registers. Inlined into one function per
// instruction set below.
template <int W>
__attribute__((always_inline)) inline void DotBlockBody(const float* rows, int row_begin,
                                                        int row_end, const float* packed,
                                                        int panel_begin, int panel_end,
                                                        Top2* row_top, LaneTop2* columns) {
  using F = typename Lanes<W>::F;
  using I = typename Lanes<W>::I;
  I lane_index;
  for (int j = 0; j < W; ++j) lane_index[j] = j;
  for (int r0 = row_begin; r0 < row_end; r0 += kRows) {
    const int tile_rows = std::min(kRows, row_end - r0);
    const float* a = rows + static_cast<size_t>(r0 - row_begin) * kDim;
    LaneTop2 lanes[kRows];
    for (int r = 0; r < kRows; ++r) lanes[r] = EmptyLanes();
    for (int p = panel_begin; p < panel_end; ++p) {
      for (int h = 0; h < kLanes; h += W) {
        const float* bp = packed + static_cast<size_t>(p) * kDim * kLanes + h;
        F acc[kRows] = {};
        if (tile_rows == kRows) {
          for (int k = 0; k < kDim; ++k) {
            const F b = Load<F>(bp + k * kLanes);
            for (int r = 0; r < kRows; ++r) acc[r] += a[r * kDim + k] * b;
          }
        } else {
          for (int k = 0; k < kDim; ++k) {
            const F b = Load<F>(bp + k * kLanes);
            for (int r = 0; r < tile_rows; ++r) acc[r] += a[r * kDim + k] * b;
          }
        }
        const I column_index = lane_index + (p * kLanes + h);
        for (int r = 0; r < tile_rows; ++r) {
          AddLanes<W>(lanes[r], h, acc[r], column_index);
          AddLanes<W>(columns[p], h, acc[r], I{} + (r0 + r));
        }
      }
    }
    for (int r = 0; r < tile_rows; ++r) {
      Top2& top = row_top[r0 + r];
      for (int j = 0; j < kLanes; ++j) {
        if (lanes[r].index[j] < 0) continue;
        top.Add(lanes[r].best[j], lanes[r].index[j]);
        if (lanes[r].second[j] > top.second) top.second = lanes[r].second[j];
      }
    }
  }
}

using DotBlockFunction = void (*)(const float*, int, int, const float*, int, int, Top2*, LaneTop2*);

__attribute__((target("arch=x86-64-v4"))) void DotBlockAvx512(const float* rows, int row_begin,
                                                              int row_end, const float* packed,
                                                              int panel_begin, int panel_end,
                                                              Top2* row_top, LaneTop2* columns) {
  DotBlockBody<16>(rows, row_begin, row_end, packed, panel_begin, panel_end, row_top, columns);
}

__attribute__((target("arch=x86-64-v3"))) void DotBlockAvx2(const float* rows, int row_begin,
                                                            int row_end, const float* packed,
                                                            int panel_begin, int panel_end,
                                                            Top2* row_top, LaneTop2* columns) {
  DotBlockBody<8>(rows, row_begin, row_end, packed, panel_begin, panel_end, row_top, columns);
}

void DotBlockSse2(const float* rows, int row_begin, int row_end, const float* packed,
                  int panel_begin, int panel_end, Top2* row_top, LaneTop2* columns) {
  DotBlockBody<4>(rows, row_begin, row_end, packed, panel_begin, panel_end, row_top, columns);
}

bool Supports(DescriptorKernel kernel) {
  __builtin_cpu_init();
  switch (kernel) {
    case DescriptorKernel::kAvx512:
      return __builtin_cpu_supports("x86-64-v4");
    case DescriptorKernel::kAvx2:
      return __builtin_cpu_supports("x86-64-v3");
    default:
      return true;
  }
}

DescriptorKernel Resolve(DescriptorKernel kernel) {
  if (kernel != DescriptorKernel::kAuto) return kernel;
  if (Supports(DescriptorKernel::kAvx512)) return DescriptorKernel::kAvx512;
  if (Supports(DescriptorKernel::kAvx2)) return DescriptorKernel::kAvx2;
  return DescriptorKernel::kSse2;
}

DotBlockFunction KernelFunction(DescriptorKernel kernel) {
  switch (Resolve(kernel)) {
    case DescriptorKernel::kAvx512:
      return DotBlockAvx512;
    case DescriptorKernel::kAvx2:
      return DotBlockAvx2;
    default:
      return DotBlockSse2;
  }
}

// Folds the lane-wise column bests into one Top2 per column.
std::vector<Top2> ColumnTops(const std::vector<LaneTop2>& columns, int count) {
  std::vector<Top2> tops(count);
  for (int c = 0; c < count; ++c) {
    const LaneTop2& l = columns[c / kLanes];
    const int j = c % kLanes;
    if (l.index[j] < 0) continue;
    tops[c].best = l.best[j];
    tops[c].second = l.second[j];
    tops[c].index = l.index[j];
  }
  return tops;
}

// COLMAP's one-way rule on dot products: the best is a match when its
// angle is within max_distance and below max_ratio × the second's.
std::vector<int> OneWay(const std::vector<Top2>& tops, const DescriptorMatchOptions& options) {
  std::vector<int> match(tops.size(), -1);
  for (size_t i = 0; i < tops.size(); ++i) {
    if (tops[i].index < 0) continue;
    const double best = std::acos(std::min(kDotToCosine * tops[i].best, 1.0));
    if (best > options.max_distance) continue;
    const double second = std::acos(std::min(kDotToCosine * tops[i].second, 1.0));
    if (best >= options.max_ratio * second) continue;
    match[i] = tops[i].index;
  }
  return match;
}

std::vector<FeatureMatch> Combine(const std::vector<Top2>& rows, const std::vector<Top2>& columns,
                                  const DescriptorMatchOptions& options) {
  const std::vector<int> forward = OneWay(rows, options);
  std::vector<int> backward;
  if (options.cross_check) backward = OneWay(columns, options);
  std::vector<FeatureMatch> matches;
  for (size_t i = 0; i < forward.size(); ++i) {
    const int j = forward[i];
    if (j < 0) continue;
    if (options.cross_check && backward[j] != static_cast<int>(i)) continue;
    matches.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
  }
  return matches;
}

void CheckDescriptors(const Descriptors& d) {
  if (d.count < 0 || d.data.size() != static_cast<size_t>(d.count) * kDim)
    throw BadInputError("descriptors: " + std::to_string(d.data.size()) + " bytes for " +
                        std::to_string(d.count) + " rows of 128");
}

// ------------------------------------------------------------ database --

struct Database {
  sqlite3* db = nullptr;
  ~Database() { sqlite3_close(db); }
};

struct Statement {
  sqlite3_stmt* s = nullptr;
  ~Statement() { sqlite3_finalize(s); }
};

[[noreturn]] void Fail(const Database& d, const std::string& path, const std::string& what) {
  throw BadInputError("COLMAP database " + path + ": " + what + ": " + sqlite3_errmsg(d.db));
}

void Prepare(const Database& d, const std::string& path, const char* sql, Statement* st) {
  if (sqlite3_prepare_v2(d.db, sql, -1, &st->s, nullptr) != SQLITE_OK)
    Fail(d, path, std::string("cannot prepare \"") + sql + "\"");
}

void Execute(const Database& d, const std::string& path, const char* sql) {
  if (sqlite3_exec(d.db, sql, nullptr, nullptr, nullptr) != SQLITE_OK)
    Fail(d, path, std::string("cannot run \"") + sql + "\"");
}

// COLMAP's pair id: the smaller image id first.
std::int64_t PairId(std::int64_t id1, std::int64_t id2) {
  constexpr std::int64_t kMaxImages = 2147483647;
  return id1 < id2 ? id1 * kMaxImages + id2 : id2 * kMaxImages + id1;
}

}  // namespace

void DescriptorMatchOptions::Check() const {
  const OptionCheck check("DescriptorMatchOptions");
  if (!(max_ratio > 0 && max_ratio <= 1)) check.Fail("max_ratio", max_ratio, "must be in (0, 1]");
  if (!(max_distance > 0 && max_distance <= M_PI / 2))
    check.Fail("max_distance", max_distance, "must be in (0, pi/2] radians");
  if (!Supports(kernel))
    check.Fail("kernel", DescriptorKernelName(kernel), "this CPU lacks its instructions");
}

bool DescriptorKernelSupported(DescriptorKernel kernel) { return Supports(kernel); }

const char* DescriptorKernelName(DescriptorKernel kernel) {
  switch (Resolve(kernel)) {
    case DescriptorKernel::kAvx512:
      return "AVX-512";
    case DescriptorKernel::kAvx2:
      return "AVX2+FMA";
    default:
      return "SSE2";
  }
}

std::vector<FeatureMatch> MatchDescriptors(const Descriptors& a, const Descriptors& b,
                                           const DescriptorMatchOptions& options) {
  options.Check();
  CheckDescriptors(a);
  CheckDescriptors(b);
  if (a.count == 0 || b.count == 0) return {};
  const std::vector<float> panels = PackPanels(b);
  const int panel_count = static_cast<int>(panels.size() / (kDim * kLanes));
  std::vector<float> rows(a.data.begin(), a.data.end());
  std::vector<Top2> row_top(a.count);
  std::vector<LaneTop2> columns(panel_count, EmptyLanes());
  const DotBlockFunction dot_block = KernelFunction(options.kernel);
  for (int p0 = 0; p0 < panel_count; p0 += kBlockPanels) {
    dot_block(rows.data(), 0, a.count, panels.data(), p0, std::min(panel_count, p0 + kBlockPanels),
              row_top.data(), columns.data());
  }
  return Combine(row_top, ColumnTops(columns, b.count), options);
}

std::vector<FeatureMatch> MatchDescriptorsReference(const Descriptors& a, const Descriptors& b,
                                                    const DescriptorMatchOptions& options) {
  options.Check();
  CheckDescriptors(a);
  CheckDescriptors(b);
  std::vector<Top2> rows(a.count), columns(b.count);
  for (int i = 0; i < a.count; ++i) {
    for (int j = 0; j < b.count; ++j) {
      double dot = 0;
      for (int k = 0; k < kDim; ++k)
        dot += static_cast<double>(a.data[static_cast<size_t>(i) * kDim + k]) *
               b.data[static_cast<size_t>(j) * kDim + k];
      rows[i].Add(static_cast<float>(dot), j);
      columns[j].Add(static_cast<float>(dot), i);
    }
  }
  return Combine(rows, columns, options);
}

DescriptorMatchSummary MatchDatabasePairs(
    const std::string& path, const std::vector<std::pair<std::string, std::string>>& pairs,
    const DescriptorMatchOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  Database d;
  if (sqlite3_open_v2(path.c_str(), &d.db, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK)
    Fail(d, path, "cannot open");
  std::map<std::string, std::int64_t> ids;
  {
    Statement st;
    Prepare(d, path, "SELECT image_id, name FROM images", &st);
    while (sqlite3_step(st.s) == SQLITE_ROW)
      ids[reinterpret_cast<const char*>(sqlite3_column_text(st.s, 1))] =
          sqlite3_column_int64(st.s, 0);
  }
  // The listed pairs, once each, by image id.
  std::vector<std::pair<std::int64_t, std::int64_t>> id_pairs;
  std::map<std::int64_t, int> slot;  // image id → index into descriptors
  {
    std::set<std::int64_t> seen;
    for (const auto& [n1, n2] : pairs) {
      const auto i1 = ids.find(n1), i2 = ids.find(n2);
      if (i1 == ids.end() || i2 == ids.end())
        throw BadInputError("COLMAP database " + path + " has no image named " +
                            (i1 == ids.end() ? n1 : n2));
      if (i1->second == i2->second) continue;
      const std::int64_t pair_id = PairId(i1->second, i2->second);
      if (!seen.insert(pair_id).second) continue;
      id_pairs.emplace_back(i1->second, i2->second);
      slot.emplace(i1->second, 0);
      slot.emplace(i2->second, 0);
    }
  }
  std::vector<Descriptors> descriptors(slot.size());
  {
    Statement st;
    Prepare(d, path, "SELECT rows, cols, data FROM descriptors WHERE image_id = ?", &st);
    int next = 0;
    for (auto& [id, index] : slot) {
      index = next++;
      sqlite3_reset(st.s);
      sqlite3_bind_int64(st.s, 1, id);
      Descriptors& out = descriptors[index];
      if (sqlite3_step(st.s) == SQLITE_ROW) {
        out.count = sqlite3_column_int(st.s, 0);
        const int cols = sqlite3_column_int(st.s, 1);
        const int bytes = sqlite3_column_bytes(st.s, 2);
        if (out.count > 0 && (cols != kDim || bytes != out.count * kDim))
          throw BadInputError("COLMAP database " + path + ": image " + std::to_string(id) +
                              " has descriptors of " + std::to_string(cols) +
                              " bytes; SIFT's are 128");
        const auto* blob = static_cast<const std::uint8_t*>(sqlite3_column_blob(st.s, 2));
        if (out.count > 0) out.data.assign(blob, blob + bytes);
      }
    }
  }
  std::vector<std::vector<FeatureMatch>> matches(id_pairs.size());
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (size_t p = 0; p < id_pairs.size(); ++p) {
    matches[p] = MatchDescriptors(descriptors[slot.at(id_pairs[p].first)],
                                  descriptors[slot.at(id_pairs[p].second)], options);
  }
  DescriptorMatchSummary summary;
  summary.kernel = DescriptorKernelName(options.kernel);
  Execute(d, path, "BEGIN TRANSACTION");
  {
    Statement insert, forget;
    Prepare(d, path,
            "INSERT OR REPLACE INTO matches (pair_id, rows, cols, data) VALUES (?, ?, 2, ?)",
            &insert);
    // A verified geometry from an earlier run would make COLMAP skip the pair.
    Prepare(d, path, "DELETE FROM two_view_geometries WHERE pair_id = ?", &forget);
    std::vector<std::uint32_t> blob;
    for (size_t p = 0; p < id_pairs.size(); ++p) {
      const auto [id1, id2] = id_pairs[p];
      blob.clear();
      // COLMAP's rows are (feature of the smaller id, feature of the larger).
      for (const auto& [f1, f2] : matches[p]) {
        blob.push_back(id1 < id2 ? f1 : f2);
        blob.push_back(id1 < id2 ? f2 : f1);
      }
      const std::int64_t pair_id = PairId(id1, id2);
      sqlite3_reset(insert.s);
      sqlite3_bind_int64(insert.s, 1, pair_id);
      sqlite3_bind_int(insert.s, 2, static_cast<int>(matches[p].size()));
      sqlite3_bind_blob(insert.s, 3, blob.data(), static_cast<int>(blob.size() * 4),
                        SQLITE_TRANSIENT);
      if (sqlite3_step(insert.s) != SQLITE_DONE) Fail(d, path, "cannot write matches");
      sqlite3_reset(forget.s);
      sqlite3_bind_int64(forget.s, 1, pair_id);
      if (sqlite3_step(forget.s) != SQLITE_DONE) Fail(d, path, "cannot clear a verified pair");
      summary.matches += static_cast<long>(matches[p].size());
    }
  }
  Execute(d, path, "COMMIT");
  summary.pairs = static_cast<int>(id_pairs.size());
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace aeroscan::reconstruction
