// Strict recursive-descent JSON reader used for scene manifests.
#include "mini_json.h"

#include <cctype>
#include <cstdlib>
#include <sstream>

namespace faep::sim::json {

const Value* Value::find(const std::string& key) const {
  for (const auto& kv : object)
    if (kv.first == key) return &kv.second;
  return nullptr;
}

std::string describe(const Value& v) {
  switch (v.type) {
    case Type::kNull: return "null";
    case Type::kBool: return v.boolean ? "true" : "false";
    case Type::kNumber: return "a number";
    case Type::kString: return "a string";
    case Type::kArray: return "an array of " + std::to_string(v.array.size()) + " element" + (v.array.size() == 1 ? "" : "s");
    case Type::kObject: return "an object";
  }
  return "?";
}

namespace {

class Parser {
 public:
  explicit Parser(const std::string& text) : s_(text) {}

  bool parseDocument(Value* out, std::string* why) {
    skipSpace();
    if (!parseValue(out, 0)) return fail(why);
    skipSpace();
    if (pos_ != s_.size()) {
      error_ = "expected end of document after the top-level value, got " + found();
      return fail(why);
    }
    return true;
  }

 private:
  static constexpr int kMaxDepth = 64;

  bool fail(std::string* why) {
    size_t line = 1, col = 1;
    for (size_t i = 0; i < err_pos_ && i < s_.size(); ++i) {
      if (s_[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    if (why) *why = "line " + std::to_string(line) + ", column " + std::to_string(col) + ": " + error_;
    return false;
  }
  bool error(const std::string& expected) {
    err_pos_ = pos_;
    error_ = "expected " + expected + ", got " + found();
    return false;
  }
  std::string found() const {
    if (pos_ >= s_.size()) return "end of file";
    const unsigned char c = static_cast<unsigned char>(s_[pos_]);
    if (std::isprint(c)) return std::string("'") + s_[pos_] + "'";
    std::ostringstream os;
    os << "byte 0x" << std::hex << static_cast<int>(c);
    return os.str();
  }
  void skipSpace() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n' || s_[pos_] == '\r')) ++pos_;
  }
  bool literal(const char* word) {
    size_t n = 0;
    while (word[n]) ++n;
    if (s_.compare(pos_, n, word) != 0) return false;
    pos_ += n;
    return true;
  }

  bool parseValue(Value* v, int depth) {
    if (depth > kMaxDepth) return error("at most 64 nested arrays/objects");
    if (pos_ >= s_.size()) return error("a value");
    const char c = s_[pos_];
    if (c == '{') return parseObject(v, depth);
    if (c == '[') return parseArray(v, depth);
    if (c == '"') {
      v->type = Type::kString;
      return parseString(&v->string);
    }
    if (c == '-' || (c >= '0' && c <= '9')) return parseNumber(v);
    if (literal("true")) {
      v->type = Type::kBool;
      v->boolean = true;
      return true;
    }
    if (literal("false")) {
      v->type = Type::kBool;
      v->boolean = false;
      return true;
    }
    if (literal("null")) {
      v->type = Type::kNull;
      return true;
    }
    return error("a value (object, array, string, number, true, false or null)");
  }

  bool parseObject(Value* v, int depth) {
    v->type = Type::kObject;
    ++pos_;  // '{'
    skipSpace();
    if (pos_ < s_.size() && s_[pos_] == '}') {
      ++pos_;
      return true;
    }
    for (;;) {
      skipSpace();
      if (pos_ >= s_.size() || s_[pos_] != '"') return error("a member name in double quotes");
      const size_t key_pos = pos_;
      std::string key;
      if (!parseString(&key)) return false;
      if (v->find(key)) {
        pos_ = key_pos;
        err_pos_ = key_pos;
        error_ = "expected unique member names, got a second \"" + key + "\"";
        return false;
      }
      skipSpace();
      if (pos_ >= s_.size() || s_[pos_] != ':') return error("':' after member name");
      ++pos_;
      skipSpace();
      Value member;
      if (!parseValue(&member, depth + 1)) return false;
      v->object.emplace_back(std::move(key), std::move(member));
      skipSpace();
      if (pos_ < s_.size() && s_[pos_] == ',') {
        ++pos_;
        continue;
      }
      if (pos_ < s_.size() && s_[pos_] == '}') {
        ++pos_;
        return true;
      }
      return error("',' or '}' after object member");
    }
  }

  bool parseArray(Value* v, int depth) {
    v->type = Type::kArray;
    ++pos_;  // '['
    skipSpace();
    if (pos_ < s_.size() && s_[pos_] == ']') {
      ++pos_;
      return true;
    }
    for (;;) {
      skipSpace();
      Value element;
      if (!parseValue(&element, depth + 1)) return false;
      v->array.push_back(std::move(element));
      skipSpace();
      if (pos_ < s_.size() && s_[pos_] == ',') {
        ++pos_;
        continue;
      }
      if (pos_ < s_.size() && s_[pos_] == ']') {
        ++pos_;
        return true;
      }
      return error("',' or ']' after array element");
    }
  }

  bool parseNumber(Value* v) {
    const size_t start = pos_;
    if (s_[pos_] == '-') ++pos_;
    auto digits = [&]() {
      const size_t from = pos_;
      while (pos_ < s_.size() && std::isdigit(static_cast<unsigned char>(s_[pos_]))) ++pos_;
      return pos_ > from;
    };
    if (pos_ < s_.size() && s_[pos_] == '0') {
      ++pos_;
    } else if (!digits()) {
      return error("a digit");
    }
    if (pos_ < s_.size() && s_[pos_] == '.') {
      ++pos_;
      if (!digits()) return error("a digit after '.'");
    }
    if (pos_ < s_.size() && (s_[pos_] == 'e' || s_[pos_] == 'E')) {
      ++pos_;
      if (pos_ < s_.size() && (s_[pos_] == '+' || s_[pos_] == '-')) ++pos_;
      if (!digits()) return error("a digit in the exponent");
    }
    v->type = Type::kNumber;
    v->number = std::strtod(s_.substr(start, pos_ - start).c_str(), nullptr);
    return true;
  }

  static void appendUtf8(unsigned cp, std::string* out) {
    if (cp < 0x80) {
      out->push_back(static_cast<char>(cp));
    } else if (cp < 0x800) {
      out->push_back(static_cast<char>(0xC0 | (cp >> 6)));
      out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else if (cp < 0x10000) {
      out->push_back(static_cast<char>(0xE0 | (cp >> 12)));
      out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    } else {
      out->push_back(static_cast<char>(0xF0 | (cp >> 18)));
      out->push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3F)));
      out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3F)));
      out->push_back(static_cast<char>(0x80 | (cp & 0x3F)));
    }
  }

  bool hex4(unsigned* cp) {
    *cp = 0;
    for (int i = 0; i < 4; ++i) {
      if (pos_ >= s_.size() || !std::isxdigit(static_cast<unsigned char>(s_[pos_]))) return error("4 hex digits after \\u");
      const char c = s_[pos_++];
      *cp = *cp * 16 + (std::isdigit(static_cast<unsigned char>(c)) ? c - '0' : (std::tolower(c) - 'a' + 10));
    }
    return true;
  }

  bool parseString(std::string* out) {
    ++pos_;  // opening quote
    out->clear();
    for (;;) {
      if (pos_ >= s_.size()) return error("'\"' to close the string");
      const char c = s_[pos_];
      if (c == '"') {
        ++pos_;
        return true;
      }
      if (static_cast<unsigned char>(c) < 0x20) return error("no control characters inside a string");
      if (c != '\\') {
        out->push_back(c);
        ++pos_;
        continue;
      }
      ++pos_;
      if (pos_ >= s_.size()) return error("an escape character");
      const char e = s_[pos_++];
      switch (e) {
        case '"': out->push_back('"'); break;
        case '\\': out->push_back('\\'); break;
        case '/': out->push_back('/'); break;
        case 'b': out->push_back('\b'); break;
        case 'f': out->push_back('\f'); break;
        case 'n': out->push_back('\n'); break;
        case 'r': out->push_back('\r'); break;
        case 't': out->push_back('\t'); break;
        case 'u': {
          unsigned cp;
          if (!hex4(&cp)) return false;
          if (cp >= 0xD800 && cp < 0xDC00) {
            unsigned lo;
            if (!literal("\\u")) return error("a low surrogate \\uDC00-\\uDFFF");
            if (!hex4(&lo)) return false;
            if (lo < 0xDC00 || lo > 0xDFFF) return error("a low surrogate \\uDC00-\\uDFFF");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          }
          appendUtf8(cp, out);
          break;
        }
        default:
          --pos_;
          return error("a valid escape (\\\" \\\\ \\/ \\b \\f \\n \\r \\t \\uXXXX)");
      }
    }
  }

  const std::string& s_;
  size_t pos_ = 0;
  size_t err_pos_ = 0;
  std::string error_;
};

}  // namespace

bool parse(const std::string& text, Value* out, std::string* why) {
  *out = Value();
  Parser p(text);
  return p.parseDocument(out, why);
}

}  // namespace faep::sim::json
