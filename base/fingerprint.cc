#include "base/fingerprint.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "base/error.h"

namespace aeroscan {
namespace {

constexpr std::uint64_t kMulA = 0x9e3779b97f4a7c15ull;
constexpr std::uint64_t kMulB = 0xc2b2ae3d27d4eb4full;

std::uint64_t Rotl(std::uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }

// MurmurHash3's finaliser: every input bit reaches every output bit.
std::uint64_t Finalise(std::uint64_t x) {
  x ^= x >> 33;
  x *= 0xff51afd7ed558ccdull;
  x ^= x >> 33;
  x *= 0xc4ceb9fe1a85ec53ull;
  x ^= x >> 33;
  return x;
}

std::uint64_t LittleEndian(const unsigned char* p) {
  std::uint64_t w = 0;
  for (int i = 7; i >= 0; --i) w = (w << 8) | p[i];
  return w;
}

}  // namespace

void Fingerprint::Word(std::uint64_t w) {
  // Two lanes with different multipliers and rotations: 128 bits of state.
  a_ = Rotl(a_ ^ (w * kMulA), 31) * kMulB;
  b_ = Rotl(b_ + (w * kMulB), 27) * kMulA + a_;
}

void Fingerprint::Absorb(const unsigned char* data, std::size_t size) {
  length_ += size;
  while (size > 0 && pending_size_ > 0) {
    pending_[pending_size_++] = *data++;
    --size;
    if (pending_size_ == 8) {
      Word(LittleEndian(pending_));
      pending_size_ = 0;
    }
  }
  for (; size >= 8; data += 8, size -= 8) Word(LittleEndian(data));
  for (; size > 0; --size) pending_[pending_size_++] = *data++;
}

Fingerprint& Fingerprint::Add(std::string_view bytes) {
  Add(static_cast<std::int64_t>(bytes.size()));
  Absorb(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
  return *this;
}

Fingerprint& Fingerprint::Add(double value) {
  // Bits, not text: 0.1 + 0.2 and 0.3 differ, as the results they make may.
  std::uint64_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  return Add(static_cast<std::int64_t>(bits));
}

Fingerprint& Fingerprint::Add(std::int64_t value) {
  unsigned char bytes[8];
  for (int i = 0; i < 8; ++i) bytes[i] = static_cast<unsigned char>(value >> (8 * i));
  Absorb(bytes, 8);
  return *this;
}

Fingerprint& Fingerprint::AddFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("cannot read " + path + " to fingerprint it");
  std::vector<char> buffer(1 << 20);
  std::int64_t size = 0;
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    const std::streamsize got = in.gcount();
    Absorb(reinterpret_cast<const unsigned char*>(buffer.data()), static_cast<std::size_t>(got));
    size += got;
  }
  if (in.bad()) throw IoError("cannot read " + path + " to fingerprint it");
  return Add(size);
}

Fingerprint& Fingerprint::AddTree(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return Add("(no folder)");
  std::vector<std::string> names;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (e.is_regular_file()) names.push_back(fs::relative(e.path(), dir).generic_string());
  }
  std::sort(names.begin(), names.end());
  Add(static_cast<std::int64_t>(names.size()));
  for (const std::string& name : names) Add(name).AddFile((fs::path(dir) / name).string());
  return *this;
}

std::string Fingerprint::Hex() const {
  Fingerprint tail = *this;
  // The partial word, zero-padded; the length tells "ab" from "ab\0".
  if (tail.pending_size_ > 0) {
    std::memset(tail.pending_ + tail.pending_size_, 0, 8 - tail.pending_size_);
    tail.Word(LittleEndian(tail.pending_));
  }
  const std::uint64_t hi = Finalise(tail.a_ ^ tail.length_);
  const std::uint64_t lo = Finalise(tail.b_ ^ Rotl(hi, 17));
  return fmt::format("{:016x}{:016x}", hi, lo);
}

const std::string& ProgramFingerprint() {
  static const std::string fingerprint = [] {
    try {
      return Fingerprint().AddFile("/proc/self/exe").Hex();
    } catch (const IoError&) {
      return std::string("unknown program");
    }
  }();
  return fingerprint;
}

}  // namespace aeroscan
