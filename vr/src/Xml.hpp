#pragma once
// Internal: the small part of XML that display files (.pvx) use: elements, attributes, comments,
// declarations. Errors name the file and the line.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace mpscave::vr::detail {

struct XmlElement {
  std::string name;
  std::vector<std::pair<std::string, std::string>> attributes;
  std::vector<XmlElement> children;
  int line = 0;
  std::optional<std::string> attribute(const std::string& key) const;
};

/// The document's root element. Throws ConfigError("file", "line N", ...) on malformed text.
XmlElement parseXml(const std::string& text, const std::string& file);

/// An attribute holding one number / three numbers separated by spaces.
double xmlNumber(const XmlElement& e, const std::string& key, const std::string& file);
Eigen::Vector3f xmlVector3(const XmlElement& e, const std::string& key, const std::string& file);

}  // namespace mpscave::vr::detail
