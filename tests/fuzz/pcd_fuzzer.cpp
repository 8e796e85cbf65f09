// PCD files (perception/pcd_reader.cpp, PCL inside): any bytes are read or rejected as bad
// input naming the file. The input is written to a scratch file since the readers take a path.
#include "fuzz_support.hpp"
#include "sepmon/perception/pcd_reader.hpp"

using namespace sepmon;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = fuzz::scratchFile(data, size, ".pcd");
  fuzz::rejectOnlyAsBadInput([&] { perception::readPcdHeader(path); });
  fuzz::rejectOnlyAsBadInput([&] {
    perception::PointCloud cloud;
    perception::readPcd(path, cloud, 0);
  });
  return 0;
}
