// Our SGM against OpenCV's StereoSGBM (MODE_HH: 8 paths; MODE_SGBM_3WAY) on
// every pair of the shared stereo data and on a rendered 1280x720 pair with
// 128 disparities: bad-1, bad-2 (dense, non-occluded), avgerr, density,
// MDE/s (W·H·D per second) and peak memory, each configuration in its own
// child process (peak = the child's ru_maxrss; "base" is a child that only
// holds the inputs). Same disparity range and thread count for all.
//
//   bench_stereo [--data DIR] [--threads N] [--reps N] [--pairs a,b] [--big]
//                [--skip-hh] [--no-accurate] [--prior] [--no-forest]
//                [--forest-train DIR] [--forest-trees N] [--forest-samples N]
//                [--p1 N --p2 N --alpha X --paths N --census 5x5|7x7|9x7
//                 --pixel none|ad|bt --pixel-weight X --isa auto|scalar|avx2|avx512]
// "ours" is the fast default (SgmOptions with fill_holes), changed by the
// options above; "ours-acc" is the accuracy preset SgmOptions::Accurate(),
// unchanged by them (--no-accurate skips it). --skip-hh skips OpenCV's slow
// MODE_HH while iterating. --prior adds SGM-P runs with the ground truth's
// disparity gradient as the prior (the best a prior can be). "oracle" is
// the best of the k scanline proposals per pixel (SGM-Forest's bound);
// "forest" is ours with --fusion forest, each shared pair with a forest
// trained in this run without it (on the other shared pairs and, with
// --forest-train DIR, more pairs), the rendered pair with the forest that
// ships in stereo/models/ (trained on other scenes); --no-forest skips it. --big adds a synthetic
// 4000x3000 pair with 256 disparities (ours only) to measure peak memory at that size.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_args.h"
#include "scenes/camera.h"
#include "scenes/pose.h"
#include "scenes/renderer.h"
#include "scenes/synthetic_scene.h"
#include "stereo/forest.h"
#include "stereo/forest_training.h"
#include "stereo/metrics.h"
#include "stereo/pfm.h"
#include "stereo/sgm.h"

namespace {

namespace fs = std::filesystem;
using aeroscan::stereo::FloatImage;
using aeroscan::stereo::Image;

struct Pair {
  std::string name;
  cv::Mat left, right;  // 8-bit BGR
  FloatImage gt;
  std::vector<std::uint8_t> mask;
  int ndisp = 0;  // multiple of 16, same for every method
};

struct Outcome {
  double bad1 = NAN, bad2 = NAN, avgerr = NAN, density = NAN, mdes = NAN, seconds = NAN;
  long peak_kb = 0;
  double prepare = NAN, aggregate = NAN, postprocess = NAN;  // ours: stage seconds of the best run
};

Image FromMat(const cv::Mat& bgr) {
  Image im;
  im.width = bgr.cols;
  im.height = bgr.rows;
  im.channels = bgr.channels();
  im.data8.assign(bgr.data, bgr.data + bgr.total() * bgr.elemSize());
  if (!bgr.isContinuous()) throw std::runtime_error("non-continuous image");
  return im;
}

Pair LoadPair(const fs::path& dir) {
  Pair p;
  p.name = dir.filename().string();
  p.left = cv::imread((dir / "im0.png").string(), cv::IMREAD_COLOR);
  p.right = cv::imread((dir / "im1.png").string(), cv::IMREAD_COLOR);
  const cv::Mat gt = cv::imread((dir / "disp0GT.png").string(), cv::IMREAD_UNCHANGED);
  std::ifstream in(dir / "meta.json");
  const nlohmann::json meta = nlohmann::json::parse(in);
  const double scale = meta.at("disp_scale").get<double>();
  p.ndisp = (meta.at("ndisp").get<int>() + 15) / 16 * 16;
  p.gt = FloatImage(gt.cols, gt.rows, NAN);
  for (int y = 0; y < gt.rows; ++y) {
    for (int x = 0; x < gt.cols; ++x) {
      const double v =
          gt.depth() == CV_16U ? gt.at<std::uint16_t>(y, x) : gt.at<std::uint8_t>(y, x);
      if (v > 0) p.gt.at(x, y) = static_cast<float>(v / scale);
    }
  }
  const fs::path mask = dir / "mask0nocc.png";
  if (fs::exists(mask)) {
    const cv::Mat m = cv::imread(mask.string(), cv::IMREAD_GRAYSCALE);
    p.mask.assign(m.data, m.data + m.total());
    for (auto& v : p.mask) v = v == 255 ? 1 : 0;
  }
  return p;
}

// Renders in a child process and hands the pair over as files: the renderer
// starts OpenMP threads, and a process that forks after that must not use
// OpenMP in the child (libgomp would hang).
Pair RenderPairUnsafe();
Pair RenderPair() {
  const fs::path dir = fs::temp_directory_path() / ("bench_stereo_" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    try {
      const Pair p = RenderPairUnsafe();
      cv::imwrite((dir / "im0.png").string(), p.left);
      cv::imwrite((dir / "im1.png").string(), p.right);
      aeroscan::stereo::WritePfm((dir / "gt.pfm").string(), p.gt);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "render: %s\n", e.what());
      _exit(1);
    }
    _exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("rendering the pair failed");
  Pair p;
  p.name = "rendered1280";
  p.left = cv::imread((dir / "im0.png").string(), cv::IMREAD_COLOR);
  p.right = cv::imread((dir / "im1.png").string(), cv::IMREAD_COLOR);
  p.gt = aeroscan::stereo::ReadPfm((dir / "gt.pfm").string());
  p.ndisp = 128;
  fs::remove_all(dir);
  return p;
}

Pair RenderPairUnsafe() {
  namespace sc = aeroscan::scenes;
  sc::SceneOptions so;
  so.preset = "block";
  so.seed = 1;
  const sc::Scene scene = sc::GenerateScene(so);
  const sc::Camera camera = sc::Camera::FromFov(1280, 720, 60.0 * sc::kPi / 180.0);
  sc::DroneAttitude att;
  att.center = Eigen::Vector3d(-60, -60, 50);
  att.heading_rad = sc::DegToRad(45);
  att.pitch_rad = sc::DegToRad(-35);
  const sc::Pose pose = sc::PoseFromAttitude(att);
  const sc::Renderer renderer(scene.mesh);
  sc::RenderOptions ro;
  ro.samples_per_pixel = 4;
  // Baseline so that the nearest surface has about 120 px of disparity.
  const sc::RenderedImage probe = renderer.Render(camera, pose, [] {
    sc::RenderOptions r;
    r.samples_per_pixel = 1;
    return r;
  }());
  float zmin = INFINITY;
  for (float z : probe.depth) zmin = std::min(zmin, z);
  const double baseline = 120.0 * zmin / camera.fx;
  const sc::StereoPair sp = sc::RenderStereoPair(renderer, camera, pose, baseline, ro);
  Pair p;
  p.name = "rendered1280";
  cv::Mat rgb(720, 1280, CV_8UC3, const_cast<std::uint8_t*>(sp.left.rgb.data()));
  cv::cvtColor(rgb, p.left, cv::COLOR_RGB2BGR);
  cv::Mat rgb2(720, 1280, CV_8UC3, const_cast<std::uint8_t*>(sp.right.rgb.data()));
  cv::cvtColor(rgb2, p.right, cv::COLOR_RGB2BGR);
  p.gt = FloatImage(1280, 720, NAN);
  for (std::size_t i = 0; i < sp.disparity.size(); ++i) p.gt.data[i] = sp.disparity[i];
  p.ndisp = 128;
  return p;
}

// Runs f in a child process; its Outcome comes back through a pipe and its
// peak resident memory from wait4.
Outcome InChild(const std::function<Outcome()>& f) {
  int fd[2];
  if (pipe(fd) != 0) throw std::runtime_error("pipe");
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    Outcome o;
    try {
      o = f();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "child: %s\n", e.what());
    }
    if (write(fd[1], &o, sizeof o) != sizeof o) _exit(1);
    _exit(0);
  }
  close(fd[1]);
  Outcome o;
  if (read(fd[0], &o, sizeof o) != sizeof o) o = Outcome();
  close(fd[0]);
  int status = 0;
  rusage ru{};
  wait4(pid, &status, 0, &ru);
  o.peak_kb = ru.ru_maxrss;
  return o;
}

void Score(const Pair& p, const FloatImage& d, Outcome* o) {
  const auto ev = aeroscan::stereo::EvaluateDisparity(d, p.gt, p.mask);
  o->bad1 = ev.nonocc.bad_1;
  o->bad2 = ev.nonocc.bad_2;
  o->avgerr = ev.nonocc.avgerr;
  o->density = ev.nonocc.density;
}

Outcome RunOpenCv(const Pair& p, int mode, int threads, int reps) {
  return InChild([&] {
    cv::setNumThreads(threads);
    auto sgbm = cv::StereoSGBM::create(0, p.ndisp, 5, 200, 800, 1, 0, 10, 100, 2, mode);
    cv::Mat disp16;
    double best = INFINITY;
    for (int r = 0; r < reps; ++r) {
      const double t0 = static_cast<double>(cv::getTickCount());
      sgbm->compute(p.left, p.right, disp16);
      best = std::min(best, (cv::getTickCount() - t0) / cv::getTickFrequency());
    }
    FloatImage d(disp16.cols, disp16.rows, NAN);
    for (int y = 0; y < disp16.rows; ++y) {
      for (int x = 0; x < disp16.cols; ++x) {
        const short v = disp16.at<short>(y, x);
        if (v >= 0) d.at(x, y) = v / 16.0f;
      }
    }
    Outcome o;
    Score(p, d, &o);
    o.seconds = best;
    o.mdes = static_cast<double>(p.left.cols) * p.left.rows * p.ndisp / best / 1e6;
    return o;
  });
}

// SGM-P prior from the ground truth: central differences where both
// neighbours are known and within 3 px of each other (not across a depth
// step), else 0.
aeroscan::stereo::DisparityGradientPrior TruePrior(const Pair& p) {
  const FloatImage& g = p.gt;
  aeroscan::stereo::DisparityGradientPrior prior;
  prior.width = g.width;
  prior.height = g.height;
  prior.dx.assign(static_cast<std::size_t>(g.width) * g.height, 0.0f);
  prior.dy = prior.dx;
  auto slope = [](float a, float b) {
    return std::isfinite(a) && std::isfinite(b) && a > 0 && b > 0 && std::abs(a - b) < 3
               ? 0.5f * (a - b)
               : 0.0f;
  };
  for (int y = 1; y + 1 < g.height; ++y) {
    for (int x = 1; x + 1 < g.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * g.width + x;
      prior.dx[i] = slope(g.at(x + 1, y), g.at(x - 1, y));
      prior.dy[i] = slope(g.at(x, y + 1), g.at(x, y - 1));
    }
  }
  return prior;
}

Outcome RunOurs(const Pair& p, const aeroscan::stereo::SgmOptions& base, int reps,
                const aeroscan::stereo::DisparityGradientPrior* prior = nullptr) {
  return InChild([&] {
    aeroscan::stereo::SgmOptions o = base;
    o.num_disparities = p.ndisp;
    const Image l = FromMat(p.left), r = FromMat(p.right);
    double best = INFINITY;
    aeroscan::stereo::SgmResult res;
    aeroscan::stereo::SgmMatcher matcher(o);  // keeps its volume across runs, as StereoSGBM does
    Outcome out;
    for (int k = 0; k < reps; ++k) {
      res = prior != nullptr ? matcher.Compute(l, r, *prior) : matcher.Compute(l, r);
      if (res.stats.seconds < best) {
        best = res.stats.seconds;
        out.prepare = res.stats.prepare_seconds;
        out.aggregate = res.stats.aggregate_seconds;
        out.postprocess = res.stats.postprocess_seconds;
      }
    }
    Score(p, res.disparity, &out);
    out.seconds = best;
    out.mdes = static_cast<double>(p.left.cols) * p.left.rows * p.ndisp / best / 1e6;
    return out;
  });
}

// The best of the k scanline proposals (ComputeDisparityWithProposals):
// per pixel the path winner closest to the ground truth, dense, no
// post-filter; what a perfect fusion of the proposals would reach. Its time
// is that of computing the proposals (both runs over the paths).
Outcome RunOracle(const Pair& p, const aeroscan::stereo::SgmOptions& base, int reps) {
  return InChild([&] {
    aeroscan::stereo::SgmOptions o = base;
    o.num_disparities = p.ndisp;
    const Image l = FromMat(p.left), r = FromMat(p.right);
    FloatImage oracle(l.width, l.height, NAN);
    double best = INFINITY;
    for (int k = 0; k < reps; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      aeroscan::stereo::ComputeDisparityWithProposals(
          l, r, o, [&](const aeroscan::stereo::ScanlineProposalRow& row) {
            for (int x = 0; x < row.width; ++x) {
              const float g = p.gt.at(x, row.y);
              float pick = NAN;
              for (int i = 0; i < row.num_paths; ++i) {
                const float d =
                    static_cast<float>(row.min_disparity + row.winners[x * row.num_paths + i]);
                if (std::isnan(pick) || (std::isfinite(g) && std::abs(d - g) < std::abs(pick - g)))
                  pick = d;
              }
              oracle.at(x, row.y) = pick;
            }
          });
      best = std::min(best,
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    Outcome out;
    Score(p, oracle, &out);
    out.seconds = best;
    out.mdes = static_cast<double>(p.left.cols) * p.left.rows * p.ndisp / best / 1e6;
    return out;
  });
}

using aeroscan::stereo::SgmOptions;

struct BenchArgs {
  std::string data = "../shared/data";
  int threads = 2, reps = 3;
  bool big = false, skip_hh = false, accurate = true, with_prior = false;
  bool forest = true;
  std::string forest_train;  // more training pairs (Middlebury layout) for the forests
  aeroscan::stereo::ForestTrainingOptions training;
  std::vector<std::string> pairs;  // empty: all
  SgmOptions ours;
};

BenchArgs ParseArgs(int argc, char** argv) {
  BenchArgs args;
  const char* env = std::getenv("AEROSCAN_DATA_DIR");
  if (env) args.data = env;
  SgmOptions& ours = args.ours;
  ours.fill_holes = true;  // dense output, scored dense
  CLI::App app{
      "SGM against OpenCV on the Middlebury pairs and a rendered one. ours: the default\n"
      "SgmOptions (dense: fill_holes), changed by the options; ours-acc: SgmOptions::Accurate()\n"
      "as it is. --prior: also ours-gtp, ours with the ground truth's disparity gradient as\n"
      "SGM-P prior, and acc-gtp, Accurate() with it in place of its slant hypotheses.",
      "bench_stereo"};
  app.add_option("--data", args.data, "the shared data folder")->capture_default_str();
  app.add_option("--threads", args.threads, "threads")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--reps", args.reps, "repetitions per timing")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--pairs", args.pairs,
                 "pairs to run (tsukuba, venus, teddy, cones, cloth3, rendered1280)")
      ->delimiter(',');
  app.add_flag("--big", args.big, "also the 4000 x 3000 rendered pair");
  app.add_flag("--skip-hh", args.skip_hh, "no OpenCV MODE_HH run");
  bool no_accurate = false, no_fill = false;
  app.add_flag("--no-accurate", no_accurate, "no ours-acc run");
  app.add_flag("--prior", args.with_prior, "also the SGM-P prior runs");
  bool no_forest = false;
  app.add_flag("--no-forest", no_forest, "no SGM-Forest runs");
  app.add_option("--forest-train", args.forest_train,
                 "a folder of more training pairs for the leave-one-out forests (as "
                 "scripts/train_forest.sh renders with FOREST_PAIRS_DIR)");
  app.add_option("--forest-trees", args.training.trees, "trees of the leave-one-out forests")
      ->capture_default_str();
  app.add_option("--forest-samples", args.training.samples_per_pair,
                 "pixels drawn per training pair")
      ->capture_default_str();
  app.add_flag("--no-fill", no_fill, "ours without hole filling");
  app.add_option("--p1", ours.p1, "SgmOptions::p1");
  app.add_option("--p2", ours.p2, "SgmOptions::p2");
  app.add_option("--alpha", ours.p2_alpha, "SgmOptions::p2_alpha");
  app.add_option("--paths", ours.num_paths, "SgmOptions::num_paths")
      ->check(CLI::IsMember({4, 8, 16}));
  app.add_option("--uniqueness", ours.uniqueness_ratio, "SgmOptions::uniqueness_ratio");
  app.add_option("--pixel-weight", ours.pixel_cost_weight, "SgmOptions::pixel_cost_weight");
  using aeroscan::stereo::CensusWindow;
  using aeroscan::stereo::KernelIsa;
  using aeroscan::stereo::PixelCost;
  app.add_option("--census", ours.census_window, "census window")
      ->transform(
          CLI::CheckedTransformer(std::map<std::string, CensusWindow>{{"5x5", CensusWindow::k5x5},
                                                                      {"7x7", CensusWindow::k7x7},
                                                                      {"9x7", CensusWindow::k9x7}},
                                  CLI::ignore_case));
  app.add_option("--pixel", ours.pixel_cost, "pixel cost beside the census")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, PixelCost>{{"none", PixelCost::kNone},
                                           {"ad", PixelCost::kAbsoluteDifference},
                                           {"bt", PixelCost::kBirchfieldTomasi}},
          CLI::ignore_case));
  app.add_option("--isa", ours.isa, "kernels")
      ->transform(
          CLI::CheckedTransformer(std::map<std::string, KernelIsa>{{"auto", KernelIsa::kAuto},
                                                                   {"scalar", KernelIsa::kScalar},
                                                                   {"avx2", KernelIsa::kAvx2},
                                                                   {"avx512", KernelIsa::kAvx512}},
                                  CLI::ignore_case));
  aeroscan::bench::ParseOrExit(app, argc, argv);
  args.accurate = !no_accurate;
  args.forest = !no_forest;
  if (no_fill) ours.fill_holes = false;
  ours.threads = args.threads;
  return args;
}

std::vector<Pair> LoadPairs(const BenchArgs& args) {
  auto wanted = [&](const std::string& name) {
    return args.pairs.empty() ||
           std::find(args.pairs.begin(), args.pairs.end(), name) != args.pairs.end();
  };
  std::vector<Pair> pairs;
  const fs::path stereo_dir = fs::path(args.data) / "stereo";
  for (const char* n : {"tsukuba", "venus", "teddy", "cones", "cloth3"}) {
    if (!wanted(n)) continue;
    if (fs::exists(stereo_dir / n / "im0.png")) pairs.push_back(LoadPair(stereo_dir / n));
  }
  if (wanted("rendered1280")) pairs.push_back(RenderPair());
  return pairs;
}

aeroscan::stereo::ForestTrainingPair TrainingPair(const Pair& p) {
  aeroscan::stereo::ForestTrainingPair t;
  t.name = p.name;
  t.left = FromMat(p.left);
  t.right = FromMat(p.right);
  t.truth = p.gt;
  t.mask = p.mask;
  t.num_disparities = p.ndisp;
  return t;
}

// SGM-Forest for each shared pair, trained without it (on the other shared
// pairs and the --forest-train pairs); for the rendered pair, the forest that
// ships with aeroscan (trained on other scenes). Each is trained in a child
// (SGM's threads must not run in a process that forks afterwards) and read
// back from a file.
std::map<std::string, std::shared_ptr<const aeroscan::stereo::SgmForest>> Forests(
    const BenchArgs& args, const std::vector<Pair>& pairs) {
  std::map<std::string, std::shared_ptr<const aeroscan::stereo::SgmForest>> forests;
  std::vector<Pair> pool;
  const fs::path stereo_dir = fs::path(args.data) / "stereo";
  for (const char* n : {"tsukuba", "venus", "teddy", "cones", "cloth3"}) {
    if (fs::exists(stereo_dir / n / "im0.png")) pool.push_back(LoadPair(stereo_dir / n));
  }
  std::vector<Pair> extra;
  if (!args.forest_train.empty()) {
    for (const auto& e : fs::directory_iterator(args.forest_train)) {
      if (fs::exists(e.path() / "meta.json")) extra.push_back(LoadPair(e.path()));
    }
  }
  const fs::path tmp = fs::temp_directory_path() / ("bench_stereo_" + std::to_string(getpid()));
  fs::create_directories(tmp);
  for (const Pair& p : pairs) {
    if (p.name == "rendered1280") {
      const std::string shipped = aeroscan::stereo::DefaultForestPath();
      if (fs::exists(shipped)) {
        forests[p.name] = std::make_shared<aeroscan::stereo::SgmForest>(
            aeroscan::stereo::SgmForest::Load(shipped, args.ours.num_paths));
      }
      continue;
    }
    const std::string file = (tmp / (p.name + ".forest")).string();
    const Outcome trained = InChild([&] {
      const auto t0 = std::chrono::steady_clock::now();
      aeroscan::stereo::ForestSamples all;
      all.num_paths = args.ours.num_paths;
      auto add = [&](const Pair& q) {
        aeroscan::stereo::SgmOptions o = args.ours;
        const aeroscan::stereo::ForestSamples s =
            aeroscan::stereo::CollectForestSamples(TrainingPair(q), o, args.training);
        all.features.insert(all.features.end(), s.features.begin(), s.features.end());
        all.labels.insert(all.labels.end(), s.labels.begin(), s.labels.end());
      };
      for (const Pair& q : pool) {
        if (q.name != p.name) add(q);
      }
      for (const Pair& q : extra) add(q);
      aeroscan::stereo::ForestTrainer trainer(args.training);
      trainer.Train(all);
      trainer.Forest().Save(file);
      Outcome o;
      o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      o.density = static_cast<double>(all.size());
      return o;
    });
    forests[p.name] = std::make_shared<aeroscan::stereo::SgmForest>(
        aeroscan::stereo::SgmForest::Load(file, args.ours.num_paths));
    std::printf("forest without %s: %.0f samples from %zu pairs, %d trees, %zu nodes, %.1f s\n",
                p.name.c_str(), trained.density, pool.size() - 1 + extra.size(),
                forests[p.name]->num_trees(), forests[p.name]->nodes().size(), trained.seconds);
  }
  fs::remove_all(tmp);
  return forests;
}

void PrintHeader(const BenchArgs& args) {
  const SgmOptions& ours = args.ours;
  std::printf(
      "bench_stereo: threads %d, best of %d runs, our kernels %s, %d paths, census %s, P1 %d P2 %d "
      "alpha %.2f\n",
      args.threads, args.reps, aeroscan::stereo::BestKernelIsa().c_str(), ours.num_paths,
      ours.census_window == aeroscan::stereo::CensusWindow::k9x7 ? "9x7" : "other", ours.p1,
      ours.p2, ours.p2_alpha);
  std::printf(
      "OpenCV %s StereoSGBM: block 5, P1 200, P2 800, uniqueness 10, speckle 100/2, disp12MaxDiff "
      "1\n",
      CV_VERSION);
  if (args.accurate) {
    const SgmOptions acc = SgmOptions::Accurate();
    std::printf(
        "ours-acc: SgmOptions::Accurate(): P1 %d P2 %d alpha %.2f, %d paths, uniqueness %d, "
        "lr %d, speckle %d/%.1f, median %d, holes filled, guided median radius %d sigma %.0f, "
        "slants",
        acc.p1, acc.p2, acc.p2_alpha, acc.num_paths, acc.uniqueness_ratio, acc.lr_tolerance,
        acc.speckle_size, acc.speckle_range, acc.median_filter ? 1 : 0, acc.guided_median_radius,
        acc.guided_median_sigma);
    for (const float b : acc.slant_hypotheses) std::printf(" %.2f", b);
    std::printf(" px/row (radius %d)\n", acc.slant_selection_radius);
  }
  std::printf(
      "bad-1/bad-2: %% of non-occluded pixels, invalid = bad (dense); avgerr px over valid; "
      "density %%\n\n");
  std::printf("%-13s %-10s %7s %7s %7s %7s %9s %8s %8s\n", "pair", "method", "bad-1", "bad-2",
              "avgerr", "density", "MDE/s", "ms", "peak MB");
}

// Every method on one pair, its rows and ratios; returns (ours, OpenCV-HH)
// bad-2.
struct PairFigures {
  Outcome ours, hh, forest, oracle;
};

PairFigures BenchPair(const BenchArgs& args, const Pair& p,
                      const std::shared_ptr<const aeroscan::stereo::SgmForest>& forest) {
  const int threads = args.threads, reps = args.reps;
  const bool accurate = args.accurate, with_prior = args.with_prior, skip_hh = args.skip_hh;
  SgmOptions acc = SgmOptions::Accurate();
  acc.threads = threads;
  const Outcome base = InChild([] { return Outcome(); });
  const Outcome hh = skip_hh ? Outcome() : RunOpenCv(p, cv::StereoSGBM::MODE_HH, threads, reps);
  const Outcome w3 = RunOpenCv(p, cv::StereoSGBM::MODE_SGBM_3WAY, threads, reps);
  const Outcome us = RunOurs(p, args.ours, reps);
  const Outcome us_acc = accurate ? RunOurs(p, acc, reps) : Outcome();
  const Outcome oracle = RunOracle(p, args.ours, reps);
  SgmOptions with_forest = args.ours;
  with_forest.fusion = aeroscan::stereo::Fusion::kForest;
  with_forest.forest = forest;
  const Outcome us_forest = forest ? RunOurs(p, with_forest, reps) : Outcome();
  const aeroscan::stereo::DisparityGradientPrior truth =
      with_prior ? TruePrior(p) : aeroscan::stereo::DisparityGradientPrior();
  const Outcome us_gtp = with_prior ? RunOurs(p, args.ours, reps, &truth) : Outcome();
  // The true prior in place of the slant hypotheses, which would be
  // offsets from it.
  SgmOptions acc_prior = acc;
  acc_prior.slant_hypotheses.clear();
  const Outcome acc_gtp = with_prior && accurate ? RunOurs(p, acc_prior, reps, &truth) : Outcome();
  auto row = [&](const char* method, const Outcome& o) {
    std::printf("%-13s %-10s %7.2f %7.2f %7.3f %7.1f %9.1f %8.1f %8.1f\n", p.name.c_str(), method,
                o.bad1, o.bad2, o.avgerr, o.density, o.mdes, o.seconds * 1e3, o.peak_kb / 1024.0);
  };
  auto ratio = [&](const char* what, const Outcome& a, const Outcome& b) {
    std::printf("%-13s %-10s %7.2f %7.2f %7s %7s %9.2f\n", p.name.c_str(), what, a.bad1 / b.bad1,
                a.bad2 / b.bad2, "", "", a.mdes / b.mdes);
  };
  if (!skip_hh) row("OpenCV-HH", hh);
  row("OpenCV-3W", w3);
  row("ours", us);
  if (accurate) row("ours-acc", us_acc);
  if (forest) row("forest", us_forest);
  row("oracle", oracle);
  if (with_prior) row("ours-gtp", us_gtp);
  if (with_prior && accurate) row("acc-gtp", acc_gtp);
  std::printf("%-13s %-10s %7.2f %7.2f %7s %7s %9.2f   (peak base %.1f MB)\n", p.name.c_str(),
              "ours/HH", us.bad1 / hh.bad1, us.bad2 / hh.bad2, "", "", us.mdes / hh.mdes,
              base.peak_kb / 1024.0);
  ratio("ours/3W", us, w3);
  std::printf("%-13s %-10s prepare %.1f ms, aggregate+WTA %.1f ms, postprocess %.1f ms\n",
              p.name.c_str(), "ours", us.prepare * 1e3, us.aggregate * 1e3, us.postprocess * 1e3);
  if (accurate) {
    ratio("acc/HH", us_acc, hh);
    ratio("acc/3W", us_acc, w3);
  }
  if (with_prior) ratio("gtp/ours", us_gtp, us);
  if (forest) ratio("forest/ours", us_forest, us);
  return {us, hh, us_forest, oracle};
}

// The 4000 x 3000 pair of random texture: speed and peak memory only.
void BenchBig(const SgmOptions& ours) {
  const int w = 4000, h = 3000, nd = 256;
  const Outcome base = InChild([] { return Outcome(); });
  const Outcome o = InChild([&] {
    Image l = Image::Grey8(w, h), r = Image::Grey8(w, h);
    std::mt19937 rng(7);
    for (auto& v : l.data8) v = static_cast<std::uint8_t>(rng());
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) r.data8[y * w + x] = l.data8[y * w + std::min(w - 1, x + 40)];
    }
    SgmOptions opt = ours;
    opt.num_disparities = nd;
    const auto res = aeroscan::stereo::ComputeDisparity(l, r, opt);
    Outcome out;
    out.seconds = res.stats.seconds;
    out.mdes = res.stats.mde_per_second;
    out.density = 100 * res.stats.valid_fraction;
    return out;
  });
  std::printf(
      "\n4000x3000, 256 disparities (random texture, ours): %.2f s, %.1f MDE/s, peak %.0f MB "
      "(child baseline %.0f MB; S volume %.0f MB)\n",
      o.seconds, o.mdes, o.peak_kb / 1024.0, base.peak_kb / 1024.0,
      4000.0 * 3000 * 256 * 2 / 1048576);
}

}  // namespace

int main(int argc, char** argv) {
  const BenchArgs args = ParseArgs(argc, argv);
  const std::vector<Pair> pairs = LoadPairs(args);
  std::map<std::string, std::shared_ptr<const aeroscan::stereo::SgmForest>> forests;
  if (args.forest) forests = Forests(args, pairs);
  PrintHeader(args);
  // Sums over the shared pairs (Outcome's figures start as NaN).
  PairFigures sum;
  for (Outcome* o : {&sum.ours, &sum.hh, &sum.forest, &sum.oracle}) o->bad1 = o->bad2 = 0;
  int n_mid = 0;
  for (const Pair& p : pairs) {
    const PairFigures f = BenchPair(args, p, forests[p.name]);
    if (p.name == "rendered1280") continue;
    const Outcome* from[] = {&f.ours, &f.hh, &f.forest, &f.oracle};
    Outcome* to[] = {&sum.ours, &sum.hh, &sum.forest, &sum.oracle};
    for (int m = 0; m < 4; ++m) {
      to[m]->bad1 += from[m]->bad1;
      to[m]->bad2 += from[m]->bad2;
    }
    ++n_mid;
  }
  if (n_mid > 0) {
    std::printf(
        "\nmean bad-2 over %d shared pairs: ours %.2f %%, OpenCV-HH %.2f %% (ours %.0f %% lower)\n",
        n_mid, sum.ours.bad2 / n_mid, sum.hh.bad2 / n_mid,
        100.0 * (1.0 - sum.ours.bad2 / sum.hh.bad2));
    if (args.forest) {
      std::printf(
          "mean over %d shared pairs, forests trained without the pair: bad-1 ours %.2f %%, forest "
          "%.2f %% (%.1f %% lower), oracle %.2f %%; bad-2 ours %.2f %%, forest %.2f %% (%.1f %% "
          "lower), oracle %.2f %%\n",
          n_mid, sum.ours.bad1 / n_mid, sum.forest.bad1 / n_mid,
          100.0 * (1.0 - sum.forest.bad1 / sum.ours.bad1), sum.oracle.bad1 / n_mid,
          sum.ours.bad2 / n_mid, sum.forest.bad2 / n_mid,
          100.0 * (1.0 - sum.forest.bad2 / sum.ours.bad2), sum.oracle.bad2 / n_mid);
    }
  }
  if (args.big) BenchBig(args.ours);
  return 0;
}
