#include "instamap/util/json.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "instamap/core/error.hpp"
#include "instamap/util/atomic_file.hpp"
#include "instamap/util/input_file.hpp"

namespace instamap::json {
namespace {

[[noreturn]] void typeError(const char* expected) {
  throw std::runtime_error(std::string("expected a JSON ") + expected);
}

class Parser {
public:
  explicit Parser(const std::string& text) : s_(text) {}

  Value parseDocument() {
    skipSpace();
    Value v = parseValue(0);
    skipSpace();
    if (pos_ != s_.size()) fail("unexpected text after the JSON value");
    return v;
  }

private:
  [[noreturn]] void fail(const std::string& what) const {
    std::size_t line = 1, col = 1;
    for (std::size_t i = 0; i < pos_ && i < s_.size(); ++i) {
      if (s_[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    throw std::runtime_error("line " + std::to_string(line) + ", column " + std::to_string(col) +
                             ": " + what);
  }
  void skipSpace() {
    while (pos_ < s_.size() &&
           (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n' || s_[pos_] == '\r'))
      ++pos_;
  }
  bool consume(char c) {
    if (pos_ < s_.size() && s_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }
  void expectWord(const char* word) {
    for (const char* p = word; *p; ++p)
      if (!consume(*p)) fail(std::string("invalid literal, expected '") + word + "'");
  }

  Value parseValue(int depth) {
    if (depth > 200) fail("nesting too deep");
    if (pos_ >= s_.size()) fail("unexpected end of input");
    const char c = s_[pos_];
    switch (c) {
      case '{': return parseObject(depth);
      case '[': return parseArray(depth);
      case '"': return Value(parseString());
      case 't': expectWord("true"); return Value(true);
      case 'f': expectWord("false"); return Value(false);
      case 'n': expectWord("null"); return Value(nullptr);
      default:
        if (c == '-' || (c >= '0' && c <= '9')) return Value(parseNumber());
        fail(std::string("unexpected character '") + c + "'");
    }
  }

  Value parseObject(int depth) {
    ++pos_;  // '{'
    Object obj;
    skipSpace();
    if (consume('}')) return Value(std::move(obj));
    while (true) {
      skipSpace();
      if (pos_ >= s_.size() || s_[pos_] != '"') fail("expected a string key");
      const std::size_t key_pos = pos_;
      std::string key = parseString();
      for (const auto& kv : obj) {
        if (kv.first == key) {
          pos_ = key_pos;
          fail("duplicate key '" + key + "'");
        }
      }
      skipSpace();
      if (!consume(':')) fail("expected ':' after key");
      skipSpace();
      obj.emplace_back(std::move(key), parseValue(depth + 1));
      skipSpace();
      if (consume(',')) continue;
      if (consume('}')) break;
      fail("expected ',' or '}' in object");
    }
    return Value(std::move(obj));
  }

  Value parseArray(int depth) {
    ++pos_;  // '['
    Array arr;
    skipSpace();
    if (consume(']')) return Value(std::move(arr));
    while (true) {
      skipSpace();
      arr.push_back(parseValue(depth + 1));
      skipSpace();
      if (consume(',')) continue;
      if (consume(']')) break;
      fail("expected ',' or ']' in array");
    }
    return Value(std::move(arr));
  }

  static void appendUtf8(std::string& out, unsigned cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }

  unsigned parseHex4() {
    if (pos_ + 4 > s_.size()) fail("truncated \\u escape");
    unsigned v = 0;
    for (int i = 0; i < 4; ++i) {
      const char h = s_[pos_++];
      v <<= 4;
      if (h >= '0' && h <= '9') v |= static_cast<unsigned>(h - '0');
      else if (h >= 'a' && h <= 'f') v |= static_cast<unsigned>(h - 'a' + 10);
      else if (h >= 'A' && h <= 'F') v |= static_cast<unsigned>(h - 'A' + 10);
      else fail("invalid \\u escape");
    }
    return v;
  }

  std::string parseString() {
    ++pos_;  // '"'
    std::string out;
    while (true) {
      if (pos_ >= s_.size()) fail("unterminated string");
      const char c = s_[pos_++];
      if (c == '"') break;
      if (static_cast<unsigned char>(c) < 0x20) fail("control character in string");
      if (c != '\\') {
        out += c;
        continue;
      }
      if (pos_ >= s_.size()) fail("unterminated escape");
      const char e = s_[pos_++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          unsigned cp = parseHex4();
          if (cp >= 0xD800 && cp < 0xDC00) {
            if (!(consume('\\') && consume('u'))) fail("unpaired surrogate");
            const unsigned lo = parseHex4();
            if (lo < 0xDC00 || lo > 0xDFFF) fail("invalid surrogate pair");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          }
          appendUtf8(out, cp);
          break;
        }
        default: fail(std::string("invalid escape '\\") + e + "'");
      }
    }
    return out;
  }

  double parseNumber() {
    const std::size_t start = pos_;
    consume('-');
    if (pos_ >= s_.size() || !(s_[pos_] >= '0' && s_[pos_] <= '9')) fail("invalid number");
    while (pos_ < s_.size() && (std::isdigit(static_cast<unsigned char>(s_[pos_])) ||
                                s_[pos_] == '.' || s_[pos_] == 'e' || s_[pos_] == 'E' ||
                                s_[pos_] == '+' || s_[pos_] == '-'))
      ++pos_;
    double v = 0.0;
    const auto r = std::from_chars(s_.data() + start, s_.data() + pos_, v);
    if (r.ec != std::errc() || r.ptr != s_.data() + pos_) {
      pos_ = start;
      fail("invalid number");
    }
    return v;
  }

  const std::string& s_;
  std::size_t pos_ = 0;
};

void appendEscaped(std::string& out, const std::string& s) {
  out += '"';
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  out += '"';
}

void appendNumber(std::string& out, double d) {
  if (!std::isfinite(d)) {
    out += "null";  // JSON has no NaN/Inf
    return;
  }
  char buf[32];
  // Whole numbers (counts, capacities, ids) as integers: 4000000, not 4e+06.
  if (d == std::floor(d) && std::abs(d) < 9007199254740992.0) {
    const auto r = std::to_chars(buf, buf + sizeof buf, static_cast<long long>(d));
    out.append(buf, r.ptr);
    return;
  }
  const auto r = std::to_chars(buf, buf + sizeof buf, d);
  out.append(buf, r.ptr);
}

void newline(std::string& out, int indent, int depth) {
  if (indent < 0) return;
  out += '\n';
  out.append(static_cast<std::size_t>(indent * depth), ' ');
}

}  // namespace

bool Value::asBool() const {
  if (!isBool()) typeError("boolean");
  return std::get<bool>(data_);
}
double Value::asNumber() const {
  if (!isNumber()) typeError("number");
  return std::get<double>(data_);
}
const std::string& Value::asString() const {
  if (!isString()) typeError("string");
  return std::get<std::string>(data_);
}
const Array& Value::asArray() const {
  if (!isArray()) typeError("array");
  return *std::get<std::shared_ptr<Array>>(data_);
}
const Object& Value::asObject() const {
  if (!isObject()) typeError("object");
  return *std::get<std::shared_ptr<Object>>(data_);
}
Array& Value::asArray() {
  if (!isArray()) typeError("array");
  auto& p = std::get<std::shared_ptr<Array>>(data_);
  if (p.use_count() > 1) p = std::make_shared<Array>(*p);  // copy on write
  return *p;
}
Object& Value::asObject() {
  if (!isObject()) typeError("object");
  auto& p = std::get<std::shared_ptr<Object>>(data_);
  if (p.use_count() > 1) p = std::make_shared<Object>(*p);
  return *p;
}

const Value* Value::find(const std::string& key) const {
  if (!isObject()) return nullptr;
  for (const auto& [k, v] : asObject())
    if (k == key) return &v;
  return nullptr;
}

const Value& Value::at(const std::string& key) const {
  if (!isObject()) typeError("object");
  const Value* v = find(key);
  if (!v) throw std::runtime_error("missing key '" + key + "'");
  return *v;
}

Value& Value::set(const std::string& key, Value v) {
  if (isNull()) *this = Value(Object{});
  Object& obj = asObject();
  for (auto& [k, old] : obj)
    if (k == key) {
      old = std::move(v);
      return old;
    }
  obj.emplace_back(key, std::move(v));
  return obj.back().second;
}

void Value::dumpTo(std::string& out, int indent, int depth) const {
  if (isNull()) {
    out += "null";
  } else if (isBool()) {
    out += asBool() ? "true" : "false";
  } else if (isNumber()) {
    appendNumber(out, asNumber());
  } else if (isString()) {
    appendEscaped(out, asString());
  } else if (isArray()) {
    const Array& a = asArray();
    // Arrays of numbers stay on one line: class-probability vectors, poses.
    bool flat = true;
    for (const auto& v : a) flat = flat && (v.isNumber() || v.isNull() || v.isBool());
    out += '[';
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (i) out += flat || indent < 0 ? (indent < 0 ? "," : ", ") : ",";
      if (!flat) newline(out, indent, depth + 1);
      a[i].dumpTo(out, indent, depth + 1);
    }
    if (!flat && !a.empty()) newline(out, indent, depth);
    out += ']';
  } else {
    const Object& o = asObject();
    out += '{';
    for (std::size_t i = 0; i < o.size(); ++i) {
      if (i) out += ',';
      newline(out, indent, depth + 1);
      appendEscaped(out, o[i].first);
      out += indent < 0 ? ":" : ": ";
      o[i].second.dumpTo(out, indent, depth + 1);
    }
    if (!o.empty()) newline(out, indent, depth);
    out += '}';
  }
}

std::string Value::dump(int indent) const {
  std::string out;
  dumpTo(out, indent, 0);
  return out;
}

Value parse(const std::string& text) { return Parser(text).parseDocument(); }

Value parseFile(const std::filesystem::path& file) {
  std::string text = util::readInputFile(file);
  util::stripUtf8Bom(text);
  try {
    return parse(text);
  } catch (const std::runtime_error& e) {
    throw InputError(file, std::string("invalid JSON: ") + e.what());
  }
}

void writeFile(const std::filesystem::path& file, const Value& value, int indent) {
  util::writeFileAtomically(file, value.dump(indent) + '\n');
}

double Value::numberAt(const std::string& key) const {
  const Value& v = at(key);
  if (!v.isNumber()) throw std::runtime_error("'" + key + "' must be a number");
  return v.asNumber();
}
const std::string& Value::stringAt(const std::string& key) const {
  const Value& v = at(key);
  if (!v.isString()) throw std::runtime_error("'" + key + "' must be a string");
  return v.asString();
}
const Array& Value::arrayAt(const std::string& key) const {
  const Value& v = at(key);
  if (!v.isArray()) throw std::runtime_error("'" + key + "' must be an array");
  return v.asArray();
}
const Object& Value::objectAt(const std::string& key) const {
  const Value& v = at(key);
  if (!v.isObject()) throw std::runtime_error("'" + key + "' must be an object");
  return v.asObject();
}
std::vector<double> Value::numbersAt(const std::string& key) const {
  std::vector<double> out;
  for (const Value& x : arrayAt(key)) {
    if (!x.isNumber()) throw std::runtime_error("'" + key + "' must hold only numbers");
    out.push_back(x.asNumber());
  }
  return out;
}
std::vector<std::string> Value::stringsAt(const std::string& key) const {
  std::vector<std::string> out;
  for (const Value& x : arrayAt(key)) {
    if (!x.isString()) throw std::runtime_error("'" + key + "' must hold only strings");
    out.push_back(x.asString());
  }
  return out;
}

}  // namespace instamap::json
