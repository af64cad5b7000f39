// Range checks of the CLI's numeric options and HOST:PORT values: a value that is not a number of
// the option's kind or lies outside its range is a usage error (exit 2) naming flag, value and range.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

namespace faep::cli {

// An integer in [lo, hi], digits only (no sign wrap: "-1" for an unsigned option is refused).
// CLI11 reports a failure as "--flag: VALUE is out of range; expected an integer in [lo, hi]".
CLI::Validator integerIn(long long lo, unsigned long long hi);
// A finite number in [lo, hi], or (lo, hi] with lo_open.
CLI::Validator numberIn(double lo, double hi, bool lo_open = false);

// The largest seed: NBVP's seed is an int, and every command takes the same seeds.
constexpr long long kMaxSeed = 2147483647;
// Simulated time limits of explorations: up to one day of flight (s).
constexpr double kMaxSimTimeS = 86400.0;

// "HOST:PORT" with PORT an integer in [min_port, 65535]; throws CommandError naming the flag.
void parseAddress(const std::string& flag, const std::string& text, int min_port, std::string* host, uint16_t* port);

// The token in a --token-file: its first line without a trailing \r or blanks; throws CommandError
// naming the flag when the file cannot be read or that line is empty.
std::string readTokenFile(const std::string& flag, const std::string& path);

}  // namespace faep::cli
