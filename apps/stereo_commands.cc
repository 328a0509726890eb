// aeroscan stereo | stereo-eval: SGM on a rectified pair, and the standard
// figures over benchmark folders (the shared Middlebury layout or KITTI's).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "apps/cli_common.h"
#include "base/atomic_file.h"
#include "base/error.h"
#include "stereo/forest.h"
#include "stereo/forest_training.h"
#include "stereo/metrics.h"
#include "stereo/pfm.h"
#include "stereo/sgm.h"

namespace aeroscan::apps {
namespace {

namespace fs = std::filesystem;

stereo::Image ReadImage(const std::string& path) {
  if (!fs::exists(path)) throw BadInputError("cannot read image " + path + ": no such file");
  const cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (m.empty())
    throw BadInputError("cannot read image " + path + ": not an image OpenCV can decode");
  if (m.depth() != CV_8U && m.depth() != CV_16U) {
    throw BadInputError("image " + path + " is neither 8- nor 16-bit");
  }
  stereo::Image im;
  im.width = m.cols;
  im.height = m.rows;
  im.channels = m.channels();
  im.bit_depth = m.depth() == CV_8U ? 8 : 16;
  const cv::Mat c = m.isContinuous() ? m : m.clone();
  if (im.bit_depth == 8) {
    im.data8.assign(c.data, c.data + c.total() * c.channels());
  } else {
    const auto* p = reinterpret_cast<const std::uint16_t*>(c.data);
    im.data16.assign(p, p + c.total() * c.channels());
  }
  return im;
}

struct SgmArgs {
  stereo::SgmOptions sgm;
  std::string census = "9x7";
  std::string pixel_cost = "bt";  // SgmOptions' default
  std::string isa = "auto";
  std::string hole_filling = "scanline";
  std::string preset = "default";
  std::string slants;  // empty: the preset's
  std::string fusion = "sum";
  std::string forest = stereo::DefaultForestPath();
};

void AddSgmOptions(CLI::App* cmd, SgmArgs* a) {
  cmd->add_option(
         "--preset", a->preset,
         "default (fast) or accurate (SgmOptions::Accurate: stronger smoothing, holes filled, "
         "colour-guided "
         "median, five slant hypotheses; 11-16x slower); options given beside it override it")
      ->capture_default_str();
  cmd->add_option("--min-disparity", a->sgm.min_disparity, "smallest disparity searched, px")
      ->capture_default_str();
  cmd->add_option("--census", a->census, "census window: 5x5, 7x7 or 9x7")->capture_default_str();
  cmd->add_option("--pixel-cost", a->pixel_cost, "term added to census: none, ad, bt")
      ->capture_default_str();
  cmd->add_option("--pixel-weight", a->sgm.pixel_cost_weight,
                  "cost units per grey level of the pixel term")
      ->capture_default_str();
  cmd->add_option("--p1", a->sgm.p1, "penalty for a disparity change of 1 (census bits)")
      ->capture_default_str();
  cmd->add_option("--p2", a->sgm.p2, "penalty for a larger change (census bits)")
      ->capture_default_str();
  cmd->add_option("--p2-alpha", a->sgm.p2_alpha, "intensity-adaptive P2 strength (0 = constant)")
      ->capture_default_str();
  cmd->add_option("--paths", a->sgm.num_paths, "aggregation paths: 4, 8 or 16")
      ->capture_default_str();
  cmd->add_option("--uniqueness", a->sgm.uniqueness_ratio, "uniqueness margin, percent (0 = off)")
      ->capture_default_str();
  cmd->add_option("--lr-tolerance", a->sgm.lr_tolerance,
                  "left-right check tolerance, px (-1 = off)")
      ->capture_default_str();
  cmd->add_option("--speckle-size", a->sgm.speckle_size, "smallest region kept, pixels (0 = off)")
      ->capture_default_str();
  cmd->add_option("--speckle-range", a->sgm.speckle_range, "disparity step within a region, px")
      ->capture_default_str();
  cmd->add_flag("!--no-subpixel", a->sgm.subpixel, "integer disparities");
  cmd->add_flag("!--no-median", a->sgm.median_filter, "no 3x3 median");
  cmd->add_option("--hole-filling", a->hole_filling,
                  "how holes are filled where the output is dense: scanline (background of "
                  "the row) or occlusion (Hirschmueller 2008: occlusions from the background, "
                  "mismatches by the median of 8 directions)")
      ->capture_default_str();
  cmd->add_option("--guided-median-radius", a->sgm.guided_median_radius,
                  "colour-guided weighted median radius, px (0 = off; SgmOptions::Accurate: 8)")
      ->capture_default_str();
  cmd->add_option("--guided-median-sigma", a->sgm.guided_median_sigma,
                  "colour difference scale of the guided median, grey levels")
      ->capture_default_str();
  cmd->add_option("--slants", a->slants,
                  "slant hypotheses, disparity px per row, comma-separated, or none: one run each, "
                  "the neighbourhood of lowest energy wins (default: none; --preset accurate: "
                  "-0.9,-0.45,0,0.45,0.9)");
  cmd->add_option("--slant-radius", a->sgm.slant_selection_radius,
                  "radius of the neighbourhood whose mean energy chooses the slant, px")
      ->capture_default_str();
  cmd->add_option("--slant-margin", a->sgm.slant_selection_margin,
                  "fraction by which a slanted run's energy must be lower than the plain run's")
      ->capture_default_str();
  cmd->add_option("--fusion", a->fusion,
                  "sum (SGM: the paths' summed costs) or forest (SGM-Forest: a trained forest "
                  "chooses among each path's winner; the paths run twice)")
      ->capture_default_str();
  cmd->add_option("--forest", a->forest,
                  "the forest for --fusion forest (aeroscan stereo-train writes one)")
      ->capture_default_str();
  cmd->add_option("--forest-min-confidence", a->sgm.forest_min_confidence,
                  "--fusion forest: pixels whose share of the forest's votes is lower are invalid")
      ->capture_default_str();
  cmd->add_option("--threads", a->sgm.threads, "threads (0 = all cores)")->capture_default_str();
  cmd->add_option("--isa", a->isa, "kernels: auto, scalar, avx2, avx512")->capture_default_str();
}

stereo::SgmOptions ToOptions(const SgmArgs& a) {
  stereo::SgmOptions o = a.sgm;
  if (a.preset == "accurate") {
    // The preset's values, except where the command line set another.
    const stereo::SgmOptions defaults, accurate = stereo::SgmOptions::Accurate();
    if (o.p1 == defaults.p1) o.p1 = accurate.p1;
    if (o.p2 == defaults.p2) o.p2 = accurate.p2;
    if (o.p2_alpha == defaults.p2_alpha) o.p2_alpha = accurate.p2_alpha;
    if (o.uniqueness_ratio == defaults.uniqueness_ratio)
      o.uniqueness_ratio = accurate.uniqueness_ratio;
    if (o.fill_holes == defaults.fill_holes) o.fill_holes = accurate.fill_holes;
    if (o.guided_median_radius == defaults.guided_median_radius)
      o.guided_median_radius = accurate.guided_median_radius;
    if (o.guided_median_sigma == defaults.guided_median_sigma)
      o.guided_median_sigma = accurate.guided_median_sigma;
    if (o.slant_selection_radius == defaults.slant_selection_radius)
      o.slant_selection_radius = accurate.slant_selection_radius;
    if (o.slant_selection_margin == defaults.slant_selection_margin)
      o.slant_selection_margin = accurate.slant_selection_margin;
    o.slant_hypotheses = accurate.slant_hypotheses;
  } else if (a.preset != "default") {
    throw BadInputError("--preset " + a.preset + ": expected default or accurate");
  }
  if (!a.slants.empty()) o.slant_hypotheses = ParseSlants(a.slants, "--slants");
  if (a.census == "5x5")
    o.census_window = stereo::CensusWindow::k5x5;
  else if (a.census == "7x7")
    o.census_window = stereo::CensusWindow::k7x7;
  else if (a.census == "9x7")
    o.census_window = stereo::CensusWindow::k9x7;
  else
    throw BadInputError("--census " + a.census + ": expected 5x5, 7x7 or 9x7");
  if (a.pixel_cost == "none")
    o.pixel_cost = stereo::PixelCost::kNone;
  else if (a.pixel_cost == "ad")
    o.pixel_cost = stereo::PixelCost::kAbsoluteDifference;
  else if (a.pixel_cost == "bt")
    o.pixel_cost = stereo::PixelCost::kBirchfieldTomasi;
  else
    throw BadInputError("--pixel-cost " + a.pixel_cost + ": expected none, ad or bt");
  if (a.isa == "auto")
    o.isa = stereo::KernelIsa::kAuto;
  else if (a.isa == "scalar")
    o.isa = stereo::KernelIsa::kScalar;
  else if (a.isa == "avx2")
    o.isa = stereo::KernelIsa::kAvx2;
  else if (a.isa == "avx512")
    o.isa = stereo::KernelIsa::kAvx512;
  else
    throw BadInputError("--isa " + a.isa + ": expected auto, scalar, avx2 or avx512");
  if (a.hole_filling == "scanline")
    o.hole_filling = stereo::HoleFilling::kScanline;
  else if (a.hole_filling == "occlusion")
    o.hole_filling = stereo::HoleFilling::kOcclusionAware;
  else
    throw BadInputError("--hole-filling " + a.hole_filling + ": expected scanline or occlusion");
  SetStereoFusion(a.fusion, a.forest, "--fusion", &o);
  o.Check();
  return o;
}

struct StereoArgs {
  SgmArgs sgm;
  std::string left, right, output, confidence;
};

void RunStereo(const StereoArgs& args) {
  const stereo::SgmOptions options = ToOptions(args.sgm);
  const fs::path out(args.output);
  if (out.extension() != ".pfm")
    throw BadInputError("-o " + args.output + ": the disparity map is written as .pfm");
  const stereo::Image left = ReadImage(args.left), right = ReadImage(args.right);
  const stereo::SgmResult r = stereo::ComputeDisparity(left, right, options);
  stereo::WritePfm(args.output, r.disparity);
  if (!args.confidence.empty()) {
    cv::Mat conf(r.confidence.height, r.confidence.width, CV_8UC1);
    for (int y = 0; y < conf.rows; ++y) {
      for (int x = 0; x < conf.cols; ++x) {
        conf.at<std::uint8_t>(y, x) =
            static_cast<std::uint8_t>(std::lround(255 * r.confidence.at(x, y)));
      }
    }
    WriteFileAtomicallyByName(args.confidence, [&](const std::string& temp) {
      if (!cv::imwrite(temp, conf)) throw IoError("cannot write " + args.confidence);
    });
  }
  std::printf(
      "disparity %dx%d, %d..%d px: %.1f %% valid, %.3f s, %.0f MDE/s (%s, %d threads)\n  %s\n",
      r.disparity.width, r.disparity.height, options.min_disparity,
      options.min_disparity + options.num_disparities - 1, 100 * r.stats.valid_fraction,
      r.stats.seconds, r.stats.mde_per_second, r.stats.isa.c_str(), r.stats.threads,
      args.output.c_str());
}

// One pair to evaluate: images, ground truth (NaN = unknown) and the
// non-occlusion mask (empty = all known pixels).
struct EvalPair {
  std::string name, left, right;
  stereo::FloatImage gt;
  stereo::FloatImage gt_noc;  // KITTI: non-occluded ground truth
  std::vector<std::uint8_t> mask;
  int ndisp = 0;
  bool kitti = false;
};

stereo::FloatImage ReadScaledDisparity(const std::string& path, double scale) {
  const cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (m.empty() || m.channels() != 1) throw BadInputError("cannot read ground truth " + path);
  stereo::FloatImage d(m.cols, m.rows, NAN);
  for (int y = 0; y < m.rows; ++y) {
    for (int x = 0; x < m.cols; ++x) {
      const double v = m.depth() == CV_16U ? m.at<std::uint16_t>(y, x) : m.at<std::uint8_t>(y, x);
      if (v > 0) d.at(x, y) = static_cast<float>(v / scale);
    }
  }
  return d;
}

EvalPair MiddleburyPair(const fs::path& dir) {
  EvalPair p;
  p.name = dir.filename().string();
  p.left = (dir / "im0.png").string();
  p.right = (dir / "im1.png").string();
  std::ifstream in(dir / "meta.json");
  nlohmann::json meta;
  try {
    meta = nlohmann::json::parse(in);
    p.ndisp = meta.at("ndisp").get<int>();
    p.gt = ReadScaledDisparity((dir / "disp0GT.png").string(), meta.at("disp_scale").get<double>());
  } catch (const nlohmann::json::exception& e) {
    throw BadInputError((dir / "meta.json").string() + ": " + e.what());
  }
  if (meta.contains("name")) p.name = meta["name"].get<std::string>();
  const fs::path mask = dir / "mask0nocc.png";
  if (fs::exists(mask)) {
    const cv::Mat m = cv::imread(mask.string(), cv::IMREAD_GRAYSCALE);
    if (m.empty()) throw BadInputError("cannot read " + mask.string());
    p.mask.resize(m.total());
    for (std::size_t i = 0; i < m.total(); ++i) p.mask[i] = m.data[i] == 255 ? 1 : 0;
  }
  return p;
}

// KITTI 2012/2015 training layout: image_2/ and image_3/ (or colored_0/1),
// disp_noc_0/ and disp_occ_0/ (or disp_noc/ and disp_occ/), frames *_10.png.
std::vector<EvalPair> KittiPairs(const fs::path& dir) {
  auto first = [&](std::initializer_list<const char*> names) {
    for (const char* n : names) {
      if (fs::is_directory(dir / n)) return dir / n;
    }
    return fs::path();
  };
  const fs::path l = first({"image_2", "colored_0", "image_0"}),
                 r = first({"image_3", "colored_1", "image_1"});
  const fs::path noc = first({"disp_noc_0", "disp_noc"}), occ = first({"disp_occ_0", "disp_occ"});
  std::vector<EvalPair> pairs;
  if (l.empty() || r.empty() || occ.empty()) return pairs;
  std::vector<fs::path> frames;
  for (const auto& e : fs::directory_iterator(occ)) {
    if (e.path().extension() == ".png") frames.push_back(e.path().filename());
  }
  std::sort(frames.begin(), frames.end());
  for (const fs::path& f : frames) {
    EvalPair p;
    p.kitti = true;
    p.name = dir.filename().string() + "/" + f.stem().string();
    p.left = (l / f).string();
    p.right = (r / f).string();
    p.gt = ReadScaledDisparity((occ / f).string(), 256.0);
    if (!noc.empty() && fs::exists(noc / f)) {
      const stereo::FloatImage n = ReadScaledDisparity((noc / f).string(), 256.0);
      p.mask.resize(n.data.size());
      for (std::size_t i = 0; i < n.data.size(); ++i) p.mask[i] = std::isfinite(n.data[i]) ? 1 : 0;
    }
    p.ndisp = 192;
    pairs.push_back(p);
  }
  return pairs;
}

std::vector<EvalPair> FindPairs(const std::string& arg) {
  const fs::path dir(arg);
  if (!fs::is_directory(dir)) throw BadInputError("stereo-eval: " + arg + " is not a folder");
  if (fs::exists(dir / "meta.json")) return {MiddleburyPair(dir)};
  std::vector<EvalPair> pairs = KittiPairs(dir);
  if (!pairs.empty()) return pairs;
  std::vector<fs::path> subs;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_directory() && fs::exists(e.path() / "meta.json")) subs.push_back(e.path());
  }
  std::sort(subs.begin(), subs.end());
  for (const fs::path& s : subs) pairs.push_back(MiddleburyPair(s));
  if (pairs.empty()) {
    throw BadInputError(
        "stereo-eval: " + arg +
        " holds no pair (im0.png, im1.png, disp0GT.png, meta.json) and no KITTI folders");
  }
  return pairs;
}

nlohmann::json ToJson(const stereo::DisparityMetrics& m) {
  return {{"pixels", m.pixels},   {"bad_0_5", m.bad_0_5},
          {"bad_1", m.bad_1},     {"bad_2", m.bad_2},
          {"bad_3", m.bad_3},     {"bad_4", m.bad_4},
          {"avgerr", m.avgerr},   {"rms", m.rms},
          {"a50", m.a50},         {"a90", m.a90},
          {"a95", m.a95},         {"a99", m.a99},
          {"density", m.density}, {"d1", m.d1}};
}

struct EvalArgs {
  SgmArgs sgm;
  std::vector<std::string> dirs;
  std::string json;
  int num_disparities = 0;
  bool no_fill = false;
};

void RunStereoEval(const EvalArgs& args) {
  stereo::SgmOptions base = ToOptions(args.sgm);
  base.fill_holes = !args.no_fill;
  std::vector<EvalPair> pairs;
  for (const std::string& d : args.dirs) {
    for (EvalPair& p : FindPairs(d)) pairs.push_back(std::move(p));
  }
  nlohmann::json report = nlohmann::json::array();
  std::printf("%-14s %6s %6s %6s %6s %7s %7s %6s %6s %6s %6s %7s %7s %6s %7s\n", "pair", "bad.5",
              "bad1", "bad2", "bad4", "avgerr", "rms", "A50", "A90", "A95", "A99", "density",
              "all-b2", "D1", "MDE/s");
  for (const EvalPair& p : pairs) {
    stereo::SgmOptions o = base;
    o.num_disparities = args.num_disparities > 0 ? args.num_disparities : p.ndisp;
    const stereo::Image left = ReadImage(p.left), right = ReadImage(p.right);
    if (left.width != p.gt.width || left.height != p.gt.height) {
      throw BadInputError(p.name + ": ground truth size differs from the images");
    }
    o.num_disparities = std::min(o.num_disparities, left.width);
    const stereo::SgmResult r = stereo::ComputeDisparity(left, right, o);
    const stereo::DisparityEvaluation ev = stereo::EvaluateDisparity(r.disparity, p.gt, p.mask);
    const auto& n = ev.nonocc;
    std::printf(
        "%-14s %6.2f %6.2f %6.2f %6.2f %7.3f %7.3f %6.2f %6.2f %6.2f %6.2f %7.1f %7.2f %6.2f "
        "%7.0f\n",
        p.name.c_str(), n.bad_0_5, n.bad_1, n.bad_2, n.bad_4, n.avgerr, n.rms, n.a50, n.a90, n.a95,
        n.a99, n.density, ev.all.bad_2, n.d1, r.stats.mde_per_second);
    report.push_back({{"pair", p.name},
                      {"layout", p.kitti ? "kitti" : "middlebury"},
                      {"num_disparities", o.num_disparities},
                      {"seconds", r.stats.seconds},
                      {"mde_per_second", r.stats.mde_per_second},
                      {"nonocc", ToJson(ev.nonocc)},
                      {"all", ToJson(ev.all)}});
  }
  std::printf(
      "bad-t: %% of non-occluded pixels with error > t px, invalid = bad%s; avgerr, rms, "
      "A-quantiles over "
      "valid pixels; all-b2: bad-2 over all known pixels; D1: KITTI (> 3 px and > 5 %%)\n",
      base.fill_holes ? " (holes filled)" : "");
  if (!args.json.empty()) {
    WriteFileAtomically(args.json, [&](std::ostream& out) { out << report.dump(2) << "\n"; });
  }
}

struct TrainArgs {
  SgmArgs sgm;
  std::vector<std::string> dirs;
  std::string output;
  std::vector<std::string> leave_out;  // pair names
  stereo::ForestTrainingOptions training;
};

// Labelled proposals from every pair (but those left out), one forest over
// them all.
void RunStereoTrain(const TrainArgs& args) {
  stereo::SgmOptions sgm = ToOptions(args.sgm);
  sgm.fusion = stereo::Fusion::kSum;
  sgm.forest = nullptr;
  if (!sgm.slant_hypotheses.empty()) {
    throw BadInputError(
        "stereo-train: the proposals come from one run; give no --slants "
        "(and not --preset accurate)");
  }
  args.training.Check();
  const std::vector<std::string>& skip = args.leave_out;
  const auto t0 = std::chrono::steady_clock::now();
  stereo::ForestSamples all;
  all.num_paths = sgm.num_paths;
  int used = 0;
  for (const std::string& d : args.dirs) {
    for (const EvalPair& p : FindPairs(d)) {
      if (std::find(skip.begin(), skip.end(), p.name) != skip.end()) {
        std::printf("%-24s left out\n", p.name.c_str());
        continue;
      }
      stereo::ForestTrainingPair t;
      t.name = p.name;
      t.left = ReadImage(p.left);
      t.right = ReadImage(p.right);
      t.truth = p.gt;
      t.mask = p.mask;
      t.min_disparity = 0;
      t.num_disparities = std::min(p.ndisp, t.left.width);
      std::size_t drawn = 0;
      const stereo::ForestSamples s = stereo::CollectForestSamples(t, sgm, args.training, &drawn);
      const long right = std::count(s.labels.begin(), s.labels.end(), 1);
      std::printf("%-24s %5dx%-5d %4d disparities: %zu pixels drawn, %zu proposals (%ld right)\n",
                  p.name.c_str(), t.left.width, t.left.height, t.num_disparities, drawn, s.size(),
                  right);
      all.features.insert(all.features.end(), s.features.begin(), s.features.end());
      all.labels.insert(all.labels.end(), s.labels.begin(), s.labels.end());
      ++used;
    }
  }
  if (used == 0) throw BadInputError("stereo-train: no pair left to train on");
  const auto t1 = std::chrono::steady_clock::now();
  stereo::ForestTrainer trainer(args.training);
  trainer.Train(all);
  const stereo::SgmForest forest = trainer.Forest();
  forest.Save(args.output);
  const auto t2 = std::chrono::steady_clock::now();
  std::printf(
      "%zu samples from %d pairs (%.1f s), %d trees, %zu nodes, trained in %.1f s: %s (%.0f kB)\n",
      all.size(), used, std::chrono::duration<double>(t1 - t0).count(), forest.num_trees(),
      forest.nodes().size(), std::chrono::duration<double>(t2 - t1).count(), args.output.c_str(),
      fs::file_size(args.output) / 1024.0);
}

}  // namespace

void AddStereoCommands(CLI::App& app) {
  auto st = std::make_shared<StereoArgs>();
  CLI::App* cmd =
      app.add_subcommand("stereo", "Semi-global matching on a rectified pair: disparity map (PFM)");
  cmd->add_option("left", st->left, "left image (8/16-bit, grey or colour)")->required();
  cmd->add_option("right", st->right, "right image, same size")->required();
  cmd->add_option("--num-disparities", st->sgm.sgm.num_disparities, "disparities searched (1..512)")
      ->required();
  cmd->add_option("-o,--output", st->output,
                  "disparity map, .pfm (Middlebury layout, inf = invalid)")
      ->required();
  cmd->add_option("--confidence", st->confidence, "confidence map, 8-bit PNG (255 = sure)");
  cmd->add_flag("--fill-holes", st->sgm.sgm.fill_holes,
                "dense output: fill invalid pixels from the background");
  AddSgmOptions(cmd, &st->sgm);
  cmd->callback([st] { RunStereo(*st); });

  auto ev = std::make_shared<EvalArgs>();
  CLI::App* eval = app.add_subcommand(
      "stereo-eval",
      "SGM over benchmark folders (shared Middlebury layout or KITTI): error figures");
  eval->add_option("dirs", ev->dirs,
                   "pair folders, folders of pair folders, or KITTI training folders")
      ->required();
  eval->add_option("--json", ev->json, "write the figures as JSON");
  eval->add_option("--num-disparities", ev->num_disparities,
                   "override the pair's ndisp (KITTI: 192)");
  eval->add_flag("--no-fill", ev->no_fill,
                 "keep invalid pixels (by default holes are filled for the dense figure)");
  AddSgmOptions(eval, &ev->sgm);
  eval->callback([ev] { RunStereoEval(*ev); });

  auto tr = std::make_shared<TrainArgs>();
  CLI::App* train = app.add_subcommand(
      "stereo-train",
      "SGM-Forest: train the forest that chooses among the scanline proposals, from pairs with "
      "a true disparity (the Middlebury layout; aeroscan render-pair writes it)");
  train->add_option("dirs", tr->dirs, "pair folders or folders of pair folders")->required();
  train->add_option("-o,--output", tr->output, "the forest file")->required();
  train
      ->add_option("--leave-out", tr->leave_out,
                   "pair names not to train on, comma-separated (for leave-one-out figures)")
      ->delimiter(',');
  train->add_option("--trees", tr->training.trees, "trees")->capture_default_str();
  train->add_option("--depth", tr->training.max_depth, "largest tree depth")->capture_default_str();
  train->add_option("--min-leaf", tr->training.min_leaf_samples, "fewest samples a node splits")
      ->capture_default_str();
  train
      ->add_option("--active-features", tr->training.active_features,
                   "features tried at each split (0: the square root of their count)")
      ->capture_default_str();
  train->add_option("--samples", tr->training.samples_per_pair, "pixels drawn per pair, at most")
      ->capture_default_str();
  train
      ->add_option("--tolerance", tr->training.tolerance_px,
                   "a proposal this close to the truth is right, px")
      ->capture_default_str();
  train->add_option("--seed", tr->training.seed, "random seed")->capture_default_str();
  AddSgmOptions(train, &tr->sgm);
  train->callback([tr] { RunStereoTrain(*tr); });
}

}  // namespace aeroscan::apps
