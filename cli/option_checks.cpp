// Range checks of numeric options and HOST:PORT values (see option_checks.h).
#include "option_checks.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "commands.h"

namespace faep::cli {
namespace {

std::string numberText(double v) {
  std::ostringstream s;
  if (std::abs(v) < 1e15 && v == std::floor(v)) {
    s << static_cast<long long>(v);
  } else {
    s.precision(6);
    s << v;
  }
  return s.str();
}

}  // namespace

CLI::Validator integerIn(long long lo, unsigned long long hi) {
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        const char* b = text.data();
        const char* e = b + text.size();
        bool ok = false, in_range = false;
        if (!text.empty() && text[0] == '-') {
          long long v = 0;
          const auto r = std::from_chars(b, e, v);
          ok = r.ec != std::errc::invalid_argument && r.ptr == e;
          in_range = r.ec == std::errc() && ok && v >= lo;
        } else {
          unsigned long long v = 0;
          const auto r = std::from_chars(b, e, v);
          ok = r.ec != std::errc::invalid_argument && r.ptr == e;
          in_range = r.ec == std::errc() && ok && v <= hi && (lo <= 0 || v >= static_cast<unsigned long long>(lo));
        }
        if (!ok) return "'" + text + "' is not an integer; expected an integer in " + range;
        if (!in_range) return text + " is out of range; expected an integer in " + range;
        return "";
      },
      "in " + range);
}

CLI::Validator numberIn(double lo, double hi, bool lo_open) {
  const std::string range = (lo_open ? "(" : "[") + numberText(lo) + ", " + numberText(hi) + "]";
  return CLI::Validator(
      [lo, hi, lo_open, range](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v))
          return "'" + text + "' is not a finite number; expected a number in " + range;
        if (v > hi || v < lo || (lo_open && v == lo)) return text + " is out of range; expected a number in " + range;
        return "";
      },
      "in " + range);
}

void parseAddress(const std::string& flag, const std::string& text, int min_port, std::string* host, uint16_t* port) {
  const std::string expected = "expected HOST:PORT with PORT in [" + std::to_string(min_port) + ", 65535], e.g. 127.0.0.1:7447";
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 >= text.size())
    throw CommandError(flag + " '" + text + "': " + expected);
  const std::string p = text.substr(colon + 1);
  int v = -1;
  const auto r = std::from_chars(p.data(), p.data() + p.size(), v);
  if (r.ec != std::errc() || r.ptr != p.data() + p.size() || v < min_port || v > 65535)
    throw CommandError(flag + " '" + text + "': port '" + p + "' is out of range; " + expected);
  *host = text.substr(0, colon);
  *port = static_cast<uint16_t>(v);
}

std::string readTokenFile(const std::string& flag, const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CommandError(flag + " " + path + ": cannot read");
  std::string t;
  std::getline(in, t);
  while (!t.empty() && (t.back() == '\r' || t.back() == ' ' || t.back() == '\t')) t.pop_back();
  if (t.empty()) throw CommandError(flag + " " + path + ": the first line is empty");
  return t;
}

}  // namespace faep::cli
