// A small strict JSON reader for scene manifests (sim must not depend on nlohmann-json).
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace faep::sim::json {

enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };

struct Value {
  Type type = Type::kNull;
  bool boolean = false;
  double number = 0.0;
  std::string string;
  std::vector<Value> array;
  std::vector<std::pair<std::string, Value>> object;  // in file order, keys unique

  const Value* find(const std::string& key) const;
};

// "a string", "a number", "an array of 2 elements", "an object", ...
std::string describe(const Value& v);

// Parses RFC 8259 JSON (no comments, no trailing commas, no duplicate keys). On failure returns
// false and sets *why to "line L, column C: expected ..., got ...".
bool parse(const std::string& text, Value* out, std::string* why);

}  // namespace faep::sim::json
