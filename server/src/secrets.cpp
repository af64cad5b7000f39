// Random ids and constant-time comparison (secrets.h).
#include "faep/server/secrets.h"

#include <algorithm>
#include <cstdint>
#include <random>

namespace faep::server {

std::string randomHex128() {
  static thread_local std::random_device rd;  // /dev/urandom (getrandom) on Linux
  static const char* kHex = "0123456789abcdef";
  std::string out;
  out.reserve(32);
  for (int i = 0; i < 4; ++i) {
    const uint32_t v = rd();
    for (int k = 0; k < 8; ++k) out += kHex[(v >> (4 * k)) & 15];
  }
  return out;
}

bool constantTimeEquals(const std::string& a, const std::string& b) {
  volatile unsigned char diff = a.size() == b.size() ? 0 : 1;
  const size_t n = std::max(a.size(), b.size());
  for (size_t i = 0; i < n; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff = static_cast<unsigned char>(diff | (x ^ y));
  }
  return diff == 0;
}

}  // namespace faep::server
