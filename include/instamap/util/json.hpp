#pragma once
/// A small JSON value type with a strict parser and a writer. Used for the
/// predictions format, instance tables, reports and model files.
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace instamap::json {

class Value;
using Array = std::vector<Value>;
/// Objects keep insertion order so that written files read naturally.
using Object = std::vector<std::pair<std::string, Value>>;

class Value {
public:
  Value() = default;
  Value(std::nullptr_t) {}
  Value(bool b) : data_(b) {}
  Value(double d) : data_(d) {}
  Value(int i) : data_(static_cast<double>(i)) {}
  Value(long i) : data_(static_cast<double>(i)) {}
  Value(long long i) : data_(static_cast<double>(i)) {}
  Value(unsigned i) : data_(static_cast<double>(i)) {}
  Value(unsigned long i) : data_(static_cast<double>(i)) {}
  Value(unsigned long long i) : data_(static_cast<double>(i)) {}
  Value(const char* s) : data_(std::string(s)) {}
  Value(std::string s) : data_(std::move(s)) {}
  Value(Array a) : data_(std::make_shared<Array>(std::move(a))) {}
  Value(Object o) : data_(std::make_shared<Object>(std::move(o))) {}

  bool isNull() const { return std::holds_alternative<std::monostate>(data_); }
  bool isBool() const { return std::holds_alternative<bool>(data_); }
  bool isNumber() const { return std::holds_alternative<double>(data_); }
  bool isString() const { return std::holds_alternative<std::string>(data_); }
  bool isArray() const { return std::holds_alternative<std::shared_ptr<Array>>(data_); }
  bool isObject() const { return std::holds_alternative<std::shared_ptr<Object>>(data_); }

  /// Typed accessors; throw std::runtime_error naming the expected type.
  bool asBool() const;
  double asNumber() const;
  const std::string& asString() const;
  const Array& asArray() const;
  const Object& asObject() const;
  Array& asArray();
  Object& asObject();

  /// Object member or nullptr.
  const Value* find(const std::string& key) const;
  /// Object member; throws std::runtime_error "missing key '<key>'".
  const Value& at(const std::string& key) const;
  /// Typed members; throw std::runtime_error naming the key ("'score' must be a number").
  double numberAt(const std::string& key) const;
  const std::string& stringAt(const std::string& key) const;
  const Array& arrayAt(const std::string& key) const;
  const Object& objectAt(const std::string& key) const;
  std::vector<double> numbersAt(const std::string& key) const;
  std::vector<std::string> stringsAt(const std::string& key) const;
  /// Appends or replaces an object member (the value must be an object).
  Value& set(const std::string& key, Value v);

  /// Serialises; indent < 0 writes one line.
  std::string dump(int indent = 2) const;

private:
  void dumpTo(std::string& out, int indent, int depth) const;
  std::variant<std::monostate, bool, double, std::string, std::shared_ptr<Array>,
               std::shared_ptr<Object>>
      data_;
};

/// Parses text (duplicate object keys are errors); throws std::runtime_error
/// "line L, column C: <problem>".
Value parse(const std::string& text);
/// Reads and parses a file; throws InputError "<file>: <problem>".
Value parseFile(const std::filesystem::path& file);
/// Writes atomically (util::AtomicFile: complete or absent); throws InputError.
void writeFile(const std::filesystem::path& file, const Value& value, int indent = 2);

}  // namespace instamap::json
