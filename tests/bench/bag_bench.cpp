// Read throughput of RealSense depth bags: 848x480 mono16 frames, lz4 (and uncompressed for
// comparison) chunks, DepthBag::readDepth frame after frame (one chunk per frame, as with
// rosbag's 768 KiB chunk threshold).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>

#include "sepmon/io/realsense_bag.hpp"

namespace {

constexpr int kFrames = 30;

std::string writeBag(sepmon::io::BagCompression compression) {
  const std::string path = std::filesystem::temp_directory_path().string() + "/sepmon_bag_bench_" +
                           std::to_string(::getpid()) + "_" +
                           std::to_string(static_cast<int>(compression)) + ".bag";
  sepmon::perception::Camera cam;  // 848 x 480 by default
  cam.name = "bench";
  sepmon::io::RealSenseBagWriter w(path, cam, 30.0, compression);
  cv::Mat depth(480, 848, CV_16UC1);
  for (int k = 0; k < kFrames; ++k) {
    // A scene-like depth map: a slanted floor (1.5..4 m) with a moving block, noise in the LSBs.
    for (int r = 0; r < depth.rows; ++r)
      for (int c = 0; c < depth.cols; ++c) {
        const bool block = std::abs(c - 300 - 10 * k) < 80 && r > 150 && r < 400;
        const int z = block ? 1200 : 1500 + 5 * r;
        depth.at<std::uint16_t>(r, c) = static_cast<std::uint16_t>(z + ((r * 31 + c * 17 + k) % 5));
      }
    w.addDepth(k / 30.0, static_cast<std::uint32_t>(k), depth);
  }
  w.close();
  return path;
}

void readBag(benchmark::State& state, sepmon::io::BagCompression compression) {
  const std::string path = writeBag(compression);
  sepmon::io::DepthBag bag(path);
  cv::Mat out;
  std::size_t i = 0;
  for (auto _ : state) {
    bag.readDepth(i, out);
    benchmark::DoNotOptimize(out.data);
    i = (i + 1) % bag.size();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["MB_per_frame_on_disk"] =
      static_cast<double>(std::filesystem::file_size(path)) / kFrames / 1e6;
  std::filesystem::remove(path);
}

void BM_ReadDepthLz4(benchmark::State& s) { readBag(s, sepmon::io::BagCompression::kLz4); }
void BM_ReadDepthUncompressed(benchmark::State& s) {
  readBag(s, sepmon::io::BagCompression::kNone);
}
BENCHMARK(BM_ReadDepthLz4)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadDepthUncompressed)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
