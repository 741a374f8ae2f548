#include "Xml.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "mpscave/vr/Errors.hpp"

namespace mpscave::vr::detail {

namespace {

class XmlParser {
 public:
  XmlParser(const std::string& text, const std::string& file) : s_(text), file_(file) {}

  XmlElement document() {
    XmlElement root;
    bool haveRoot = false;
    while (true) {
      skipMisc();
      if (pos_ >= s_.size()) break;
      if (haveRoot) fail("text after the root element");
      if (s_[pos_] != '<') fail("expected '<'");
      root = element();
      haveRoot = true;
    }
    if (!haveRoot) fail("no root element");
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw ConfigError(file_, "line " + std::to_string(line()), "malformed XML: " + what);
  }
  int line() const {
    int n = 1;
    for (std::size_t i = 0; i < pos_ && i < s_.size(); ++i) n += s_[i] == '\n';
    return n;
  }
  bool startsWith(const char* p) const { return s_.compare(pos_, std::char_traits<char>::length(p), p) == 0; }
  void skipSpace() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  void skipUntil(const char* end) {
    const std::size_t e = s_.find(end, pos_);
    if (e == std::string::npos) fail(std::string("missing '") + end + "'");
    pos_ = e + std::char_traits<char>::length(end);
  }
  /// Whitespace, comments, declarations and processing instructions.
  void skipMisc() {
    while (true) {
      skipSpace();
      if (startsWith("<!--"))
        skipUntil("-->");
      else if (startsWith("<?"))
        skipUntil("?>");
      else if (startsWith("<!"))
        skipUntil(">");
      else
        return;
    }
  }
  std::string name() {
    const std::size_t start = pos_;
    while (pos_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == '_' ||
                                s_[pos_] == '-' || s_[pos_] == '.' || s_[pos_] == ':'))
      ++pos_;
    if (pos_ == start) fail("expected a name");
    return s_.substr(start, pos_ - start);
  }
  std::string unescape(const std::string& v) {
    std::string out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i] != '&') {
        out += v[i];
        continue;
      }
      const std::size_t semi = v.find(';', i);
      if (semi == std::string::npos) fail("'&' without ';' in an attribute");
      const std::string entity = v.substr(i + 1, semi - i - 1);
      if (entity == "lt") out += '<';
      else if (entity == "gt") out += '>';
      else if (entity == "amp") out += '&';
      else if (entity == "quot") out += '"';
      else if (entity == "apos") out += '\'';
      else fail("unknown entity &" + entity + ";");
      i = semi;
    }
    return out;
  }
  XmlElement element() {
    XmlElement e;
    e.line = line();
    ++pos_;  // '<'
    e.name = name();
    while (true) {
      skipSpace();
      if (pos_ >= s_.size()) fail("element <" + e.name + "> is not closed");
      if (startsWith("/>")) {
        pos_ += 2;
        return e;
      }
      if (s_[pos_] == '>') {
        ++pos_;
        break;
      }
      std::string key = name();
      skipSpace();
      if (pos_ >= s_.size() || s_[pos_] != '=') fail("attribute " + key + " has no value");
      ++pos_;
      skipSpace();
      if (pos_ >= s_.size() || (s_[pos_] != '"' && s_[pos_] != '\'')) fail("attribute " + key + ": expected a quote");
      const char quote = s_[pos_++];
      const std::size_t end = s_.find(quote, pos_);
      if (end == std::string::npos) fail("attribute " + key + ": missing closing quote");
      e.attributes.emplace_back(std::move(key), unescape(s_.substr(pos_, end - pos_)));
      pos_ = end + 1;
    }
    // Content: child elements; text is ignored.
    while (true) {
      const std::size_t lt = s_.find('<', pos_);
      if (lt == std::string::npos) fail("element <" + e.name + "> is not closed");
      pos_ = lt;
      if (startsWith("</")) {
        pos_ += 2;
        const std::string closing = name();
        if (closing != e.name) fail("</" + closing + "> closes <" + e.name + ">");
        skipSpace();
        if (pos_ >= s_.size() || s_[pos_] != '>') fail("expected '>'");
        ++pos_;
        return e;
      }
      if (startsWith("<!--") || startsWith("<?") || startsWith("<!")) {
        skipMisc();
        continue;
      }
      e.children.push_back(element());
    }
  }

  const std::string& s_;
  const std::string& file_;
  std::size_t pos_ = 0;
};

std::string place(const XmlElement& e) { return "line " + std::to_string(e.line) + ", <" + e.name + ">"; }

}  // namespace

std::optional<std::string> XmlElement::attribute(const std::string& key) const {
  for (const auto& [k, v] : attributes)
    if (k == key) return v;
  return std::nullopt;
}

XmlElement parseXml(const std::string& text, const std::string& file) { return XmlParser(text, file).document(); }

double xmlNumber(const XmlElement& e, const std::string& key, const std::string& file) {
  const auto v = e.attribute(key);
  if (!v) throw ConfigError(file, place(e), "missing attribute " + key);
  char* end = nullptr;
  const double x = std::strtod(v->c_str(), &end);
  while (end && std::isspace(static_cast<unsigned char>(*end))) ++end;
  if (end == v->c_str() || (end && *end) || !std::isfinite(x))
    throw ConfigError(file, place(e), key + "=\"" + *v + "\": expected a number");
  return x;
}

Eigen::Vector3f xmlVector3(const XmlElement& e, const std::string& key, const std::string& file) {
  const auto v = e.attribute(key);
  if (!v) throw ConfigError(file, place(e), "missing attribute " + key);
  std::istringstream in(*v);
  double x[3];
  std::string rest;
  if (!(in >> x[0] >> x[1] >> x[2]) || (in >> rest) || !std::isfinite(x[0] + x[1] + x[2]) ||
      std::abs(x[0]) + std::abs(x[1]) + std::abs(x[2]) > 1e6)
    throw ConfigError(file, place(e), key + "=\"" + *v + "\": expected three numbers (x y z)");
  return Eigen::Vector3d(x[0], x[1], x[2]).cast<float>();
}

}  // namespace mpscave::vr::detail
