#include "JsonReader.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include "mpscave/vr/Errors.hpp"

namespace mpscave::vr::detail {

json readJsonFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "", "cannot open the file");
  std::stringstream text;
  text << in.rdbuf();
  return parseJsonText(text.str(), path);
}

json parseJsonText(const std::string& text, const std::string& file) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    throw ConfigError(file, "byte " + std::to_string(e.byte), std::string("not valid JSON: ") + e.what());
  } catch (const json::exception& e) {  // a number out of double's range (1e999)
    throw ConfigError(file, "", std::string("not valid JSON: ") + e.what());
  }
}

std::string joinWords(const std::vector<std::string>& words) {
  std::string s;
  for (std::size_t i = 0; i < words.size(); ++i) s += (i ? ", \"" : "\"") + words[i] + "\"";
  return s;
}

JsonObject::JsonObject(const json& value, std::string pointer, const std::string& file,
                       std::initializer_list<const char*> keys)
    : value_(value), pointer_(std::move(pointer)), file_(file) {
  if (!value_.is_object())
    fail(pointer_.empty() ? "/" : pointer_, std::string("expected an object, got ") + value_.type_name());
  for (const auto& item : value_.items()) {
    bool known = false;
    std::string list;
    for (const char* k : keys) {
      known = known || item.key() == k;
      list += std::string(list.empty() ? "" : ", ") + k;
    }
    if (!known) fail(pointer_ + "/" + item.key(), "unknown key; expected one of: " + list);
  }
}

void JsonObject::fail(const std::string& where, const std::string& what) const {
  throw ConfigError(file_, "at " + where, what);
}

const json* JsonObject::find(const char* key) const {
  const auto it = value_.find(key);
  return it == value_.end() || it->is_null() ? nullptr : &*it;
}

bool JsonObject::has(const char* key) const { return find(key) != nullptr; }

const json& JsonObject::raw(const char* key) const {
  const json* v = find(key);
  if (!v) fail(at(key), "missing required value");
  return *v;
}

double JsonObject::number(const char* key, double min, double max, std::optional<double> fallback) const {
  const json* v = find(key);
  if (!v) {
    if (fallback) return *fallback;
    fail(at(key), "missing required number");
  }
  if (!v->is_number()) fail(at(key), std::string("expected a number, got ") + v->type_name());
  const double x = v->get<double>();
  if (!std::isfinite(x) || x < min || x > max) {
    std::ostringstream s;
    s << "value " << x << " out of range; expected " << min << " to " << max;
    fail(at(key), s.str());
  }
  return x;
}

int JsonObject::integer(const char* key, int min, int max, std::optional<int> fallback) const {
  const json* v = find(key);
  if (!v) {
    if (fallback) return *fallback;
    fail(at(key), "missing required integer");
  }
  if (!v->is_number_integer()) fail(at(key), std::string("expected an integer, got ") + v->type_name());
  const long long x = v->get<long long>();
  if (x < min || x > max)
    fail(at(key), "value " + std::to_string(x) + " out of range; expected " + std::to_string(min) + " to " +
                      std::to_string(max));
  return static_cast<int>(x);
}

bool JsonObject::boolean(const char* key, std::optional<bool> fallback) const {
  const json* v = find(key);
  if (!v) {
    if (fallback) return *fallback;
    fail(at(key), "missing required true or false");
  }
  if (!v->is_boolean()) fail(at(key), std::string("expected true or false, got ") + v->type_name());
  return v->get<bool>();
}

std::string JsonObject::text(const char* key, std::optional<std::string> fallback) const {
  const json* v = find(key);
  if (!v) {
    if (fallback) return *fallback;
    fail(at(key), "missing required string");
  }
  if (!v->is_string()) fail(at(key), std::string("expected a string, got ") + v->type_name());
  return v->get<std::string>();
}

std::string JsonObject::word(const char* key, const std::vector<std::string>& words,
                             std::optional<std::string> fallback) const {
  const json* v = find(key);
  if (!v && fallback) return *fallback;
  if (!v) fail(at(key), "missing required word; expected one of " + joinWords(words));
  if (!v->is_string())
    fail(at(key), "expected a word (" + joinWords(words) + "), got " + std::string(v->type_name()));
  const std::string s = v->get<std::string>();
  for (const auto& w : words)
    if (w == s) return s;
  fail(at(key), "unknown word \"" + s + "\"; expected one of " + joinWords(words));
}

Eigen::Vector3f JsonObject::vector3(const char* key, std::optional<Eigen::Vector3f> fallback) const {
  const json* v = find(key);
  if (!v) {
    if (fallback) return *fallback;
    fail(at(key), "missing required [x, y, z]");
  }
  if (!v->is_array() || v->size() != 3)
    fail(at(key), "expected [x, y, z], got " +
                      (v->is_array() ? std::to_string(v->size()) + " elements" : std::string(v->type_name())));
  Eigen::Vector3f out;
  for (int i = 0; i < 3; ++i) {
    const json& e = (*v)[static_cast<std::size_t>(i)];
    if (!e.is_number() || !std::isfinite(e.get<double>()) || std::abs(e.get<double>()) > 1e6)
      fail(at(key) + "/" + std::to_string(i), "expected a finite number, got " + e.dump());
    out[i] = e.get<float>();
  }
  return out;
}

std::pair<int, int> JsonObject::integerPair(const char* key, int min, int max,
                                            std::optional<std::pair<int, int>> fallback) const {
  const json* v = find(key);
  if (!v) {
    if (fallback) return *fallback;
    fail(at(key), "missing required [width, height]");
  }
  if (!v->is_array() || v->size() != 2) fail(at(key), "expected [width, height], got " + v->dump());
  int out[2];
  for (int i = 0; i < 2; ++i) {
    const json& e = (*v)[static_cast<std::size_t>(i)];
    if (!e.is_number_integer() || e.get<long long>() < min || e.get<long long>() > max)
      fail(at(key) + "/" + std::to_string(i), "expected an integer from " + std::to_string(min) + " to " +
                                                  std::to_string(max) + ", got " + e.dump());
    out[i] = e.get<int>();
  }
  return {out[0], out[1]};
}

JsonObject JsonObject::object(const char* key, std::initializer_list<const char*> keys) const {
  const json* v = find(key);
  return JsonObject(v ? *v : json::object(), at(key), file_, keys);
}

const json& JsonObject::array(const char* key) const {
  const json* v = find(key);
  if (!v || !v->is_array()) fail(at(key), std::string("expected an array, got ") + (v ? v->type_name() : "nothing"));
  return *v;
}

}  // namespace mpscave::vr::detail
