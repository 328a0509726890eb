// A 128-bit fingerprint of bytes, numbers and files, for telling whether
// what a stage read has changed since it last ran (resuming a killed run).
// It guards against change, not against an adversary. The value depends
// only on what was added, in order, so it is the same across runs and builds.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace aeroscan {

class Fingerprint {
 public:
  // Each Add is length-delimited: Add("ab").Add("c") != Add("a").Add("bc").
  Fingerprint& Add(std::string_view bytes);
  Fingerprint& Add(const char* text) { return Add(std::string_view(text)); }
  Fingerprint& Add(const std::string& text) { return Add(std::string_view(text)); }
  Fingerprint& Add(double value);
  Fingerprint& Add(std::int64_t value);
  Fingerprint& Add(int value) { return Add(static_cast<std::int64_t>(value)); }
  Fingerprint& Add(bool value) { return Add(static_cast<std::int64_t>(value)); }
  // A file's contents (through symbolic links); throws IoError naming it
  // when it cannot be read.
  Fingerprint& AddFile(const std::string& path);
  // Every regular file under a folder, by name relative to it (sorted) and
  // contents; a missing folder adds a marker of its own.
  Fingerprint& AddTree(const std::string& dir);

  // 32 lower-case hex digits.
  std::string Hex() const;

 private:
  void Absorb(const unsigned char* data, std::size_t size);
  void Word(std::uint64_t w);

  std::uint64_t a_ = 0x243f6a8885a308d3ull, b_ = 0x13198a2e03707344ull;
  std::uint64_t length_ = 0;
  unsigned char pending_[8] = {};
  int pending_size_ = 0;
};

// The running program's own file (/proc/self/exe), computed once: what
// another build of aeroscan made is made again, since its code may compute
// otherwise. "unknown program" where the file cannot be read.
const std::string& ProgramFingerprint();

}  // namespace aeroscan
