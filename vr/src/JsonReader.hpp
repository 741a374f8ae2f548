#pragma once
// Internal: reads the vr layer's JSON files (display and tracking configurations, scripted paths) with
// errors that name the file, the JSON pointer and what was expected.

#include <Eigen/Core>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace mpscave::vr::detail {

using json = nlohmann::json;

/// Parses a whole file; a syntax error names the file and the byte.
json readJsonFile(const std::string& path);
/// Parses JSON text from `file` (for messages): ConfigError for a syntax error (naming the byte) or a
/// number out of double's range.
json parseJsonText(const std::string& text, const std::string& file);

/// One JSON object: unknown keys are rejected when it is made.
class JsonObject {
 public:
  JsonObject(const json& value, std::string pointer, const std::string& file,
             std::initializer_list<const char*> keys);

  bool has(const char* key) const;
  std::string at(const char* key) const { return pointer_ + "/" + key; }
  const std::string& pointer() const { return pointer_; }
  const std::string& file() const { return file_; }
  const json& raw(const char* key) const;

  double number(const char* key, double min, double max, std::optional<double> fallback = {}) const;
  int integer(const char* key, int min, int max, std::optional<int> fallback = {}) const;
  bool boolean(const char* key, std::optional<bool> fallback = {}) const;
  std::string text(const char* key, std::optional<std::string> fallback = {}) const;
  std::string word(const char* key, const std::vector<std::string>& words,
                   std::optional<std::string> fallback = {}) const;
  Eigen::Vector3f vector3(const char* key, std::optional<Eigen::Vector3f> fallback = {}) const;
  /// [a, b] integers, each in [min, max]
  std::pair<int, int> integerPair(const char* key, int min, int max,
                                  std::optional<std::pair<int, int>> fallback = {}) const;
  JsonObject object(const char* key, std::initializer_list<const char*> keys) const;
  /// The array at `key` (required), its elements checked by the caller.
  const json& array(const char* key) const;

  [[noreturn]] void fail(const std::string& where, const std::string& what) const;

 private:
  const json* find(const char* key) const;
  json value_;
  std::string pointer_;
  std::string file_;
};

std::string joinWords(const std::vector<std::string>& words);

}  // namespace mpscave::vr::detail
