#pragma once
// A stable LSD radix sort on an unsigned key of the elements (internal to perception/): 11
// bits a pass, as many passes as `bits`. Equal keys keep their order, so elements appended in
// a tie-breaking order come out as a comparison sort on (key, that order) would leave them.
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

namespace sepmon::perception::detail {

/// Sorts v by key(element) (an unsigned value below 2^bits, bits ≤ 64); `buffer` is scratch.
template <typename T, typename Key>
void radixSort(std::vector<T>& v, std::vector<T>& buffer, int bits, Key key) {
  constexpr int kDigit = 11;
  constexpr std::uint64_t kBuckets = std::uint64_t{1} << kDigit;
  buffer.resize(v.size());
  std::vector<T>* from = &v;
  std::vector<T>* to = &buffer;
  for (int shift = 0; shift < bits; shift += kDigit) {
    std::array<std::uint32_t, kBuckets> start{};
    for (const T& e : *from) ++start[(key(e) >> shift) & (kBuckets - 1)];
    std::uint32_t next = 0;
    for (std::uint32_t& s : start) {
      const std::uint32_t count = s;
      s = next;
      next += count;
    }
    for (const T& e : *from) (*to)[start[(key(e) >> shift) & (kBuckets - 1)]++] = e;
    std::swap(from, to);
  }
  if (from != &v) v.swap(buffer);
}

}  // namespace sepmon::perception::detail
