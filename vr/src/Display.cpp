#include "mpscave/vr/Display.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <tuple>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "JsonReader.hpp"
#include "Xml.hpp"
#include "mpscave/vr/Errors.hpp"

namespace mpscave::vr {

using detail::json;
using detail::JsonObject;

namespace {

constexpr float kDegree = 3.14159265358979f / 180.0f;
constexpr int kMaxPixels = 16384;

struct ModeName {
  StereoMode mode;
  const char* word;
};
constexpr ModeName kModes[] = {{StereoMode::Mono, "mono"},
                               {StereoMode::Separate, "separate"},
                               {StereoMode::SideBySide, "side-by-side"},
                               {StereoMode::TopBottom, "top-bottom"},
                               {StereoMode::FrameSequential, "frame-sequential"},
                               {StereoMode::Anaglyph, "anaglyph"}};

std::string screenPlace(const std::string& kind, const std::string& name, const std::string& where) {
  return kind + " \"" + name + "\" (" + where + ")";
}

/// Corners must form a rectangle of non-zero area; the message names the file and the wall.
void checkRectangle(const ScreenCorners& c, const std::string& file, const std::string& place) {
  const Eigen::Vector3f a = c.lowerRight - c.lowerLeft, b = c.upperLeft - c.lowerLeft;
  const float w = a.norm(), h = b.norm();
  if (!(w >= 1e-3f) || !(h >= 1e-3f) || !(a.cross(b).norm() >= 1e-6f)) {
    std::ostringstream s;
    s << "corners do not form a rectangle: zero area (lower-left to lower-right " << w
      << " m, lower-left to upper-left " << h << " m, area " << a.cross(b).norm() << " m^2)";
    throw ConfigError(file, place, s.str());
  }
  const float cosine = a.dot(b) / (w * h);
  if (std::abs(cosine) > 1e-3f) {  // 0.06 degrees
    std::ostringstream s;
    s << "corners do not form a rectangle: the sides from the lower-left corner meet at "
      << std::acos(std::clamp(cosine, -1.0f, 1.0f)) / kDegree << " degrees, not 90";
    throw ConfigError(file, place, s.str());
  }
}

void checkPixels(int width, int height, const std::string& file, const std::string& place) {
  if (width < 1 || height < 1 || width > kMaxPixels || height > kMaxPixels)
    throw ConfigError(file, place,
                      "pixel size " + std::to_string(width) + "x" + std::to_string(height) +
                          " out of range; expected 1 to " + std::to_string(kMaxPixels) + " each");
}

void checkPattern(const std::string& pattern, const std::string& file, const std::string& where) {
  if (pattern.find("{frame}") == std::string::npos || pattern.find("{eye}") == std::string::npos)
    throw ConfigError(file, where, "file pattern \"" + pattern + "\" needs {eye} and {frame}");
  if (pattern.find('/') != std::string::npos || pattern.find("..") != std::string::npos)
    throw ConfigError(file, where, "file pattern \"" + pattern + "\" must be a plain file name");
}

/// "pixels": [width, height]; integer sizes out of range are reported with the screen's name (`place`).
std::pair<int, int> readPixels(const JsonObject& o, const std::string& place) {
  if (o.has("pixels")) {
    const json& p = o.raw("pixels");
    if (p.is_array() && p.size() == 2 && p[0].is_number_integer() && p[1].is_number_integer())
      checkPixels(p[0].get<int>(), p[1].get<int>(), o.file(), place);
  }
  return o.integerPair("pixels", 1, kMaxPixels);
}

StereoMode readMode(const JsonObject& o, const char* key, StereoMode fallback) {
  return *parseStereoMode(o.word(key, stereoModeWords(), std::string(stereoModeName(fallback))));
}

std::optional<WindowPlacement> readWindow(const JsonObject& output) {
  if (!output.has("window")) return std::nullopt;
  const JsonObject w = output.object("window", {"position", "screen", "fullscreen"});
  WindowPlacement p;
  const auto [x, y] = w.integerPair("position", -65536, 65536, std::pair{0, 0});
  p.x = x;
  p.y = y;
  p.screen = w.integer("screen", 0, 64, 0);
  p.fullscreen = w.boolean("fullscreen", true);
  return p;
}

void readOutput(const JsonObject& parent, Screen& s) {
  const JsonObject out = parent.object("output", {"file", "window"});
  s.filePattern = out.text("file", s.filePattern);
  checkPattern(s.filePattern, out.file(), out.at("file"));
  s.window = readWindow(out);
}

FovAngles readFov(const JsonObject& eye) {
  const JsonObject f = eye.object("fov_deg", {"left", "right", "up", "down"});
  FovAngles a;
  a.left = static_cast<float>(f.number("left", -89.0, 89.0)) * kDegree;
  a.right = static_cast<float>(f.number("right", -89.0, 89.0)) * kDegree;
  a.up = static_cast<float>(f.number("up", -89.0, 89.0)) * kDegree;
  a.down = static_cast<float>(f.number("down", -89.0, 89.0)) * kDegree;
  if (!(a.left < a.right)) f.fail(f.pointer(), "left must be less than right (left is normally negative)");
  if (!(a.down < a.up)) f.fail(f.pointer(), "down must be less than up (down is normally negative)");
  return a;
}

void readCommon(const JsonObject& root, Display& d) {
  d.name = root.text("name", std::filesystem::path(d.file).stem().string());
  d.description = root.text("description", std::string());
  const JsonObject stereo = root.object("stereo", {"mode", "eye_separation", "swap_eyes"});
  d.eyeSeparation = static_cast<float>(stereo.number("eye_separation", 0.0, 0.5, d.eyeSeparation));
  d.swapEyes = stereo.boolean("swap_eyes", false);
  const JsonObject clip = root.object("clip", {"near", "far"});
  d.near = static_cast<float>(clip.number("near", 1e-4, 10.0, d.near));
  d.far = static_cast<float>(clip.number("far", 0.1, 1e6, d.far));
  if (!(d.far > d.near)) clip.fail(clip.pointer(), "far must be beyond near");
}

void readCave(const JsonObject& root, Display& d) {
  const StereoMode mode = readMode(root.object("stereo", {"mode", "eye_separation", "swap_eyes"}), "mode",
                                   StereoMode::Separate);
  const json& walls = root.array("walls");
  if (walls.empty()) root.fail(root.at("walls"), "a CAVE needs at least one wall");
  std::set<std::string> names;
  for (std::size_t i = 0; i < walls.size(); ++i) {
    const std::string where = "/walls/" + std::to_string(i);
    const JsonObject w(walls[i], where, d.file,
                       {"name", "lower_left", "lower_right", "upper_left", "pixels", "stereo", "output"});
    Screen s;
    s.name = w.text("name");
    if (s.name.empty() || s.name.find_first_of("/\\ ") != std::string::npos)
      w.fail(w.at("name"), "a wall name must be a non-empty word without spaces or slashes");
    if (!names.insert(s.name).second) w.fail(w.at("name"), "two walls are named \"" + s.name + "\"");
    const std::string place = screenPlace("wall", s.name, where);
    // Sizes first: a zero or negative size is reported as such, before the corners are looked at.
    std::tie(s.width, s.height) = readPixels(w, place);
    s.corners = ScreenCorners{w.vector3("lower_left"), w.vector3("lower_right"), w.vector3("upper_left")};
    checkRectangle(*s.corners, d.file, place);
    s.stereo = readMode(w, "stereo", mode);
    readOutput(w, s);
    d.screens.push_back(std::move(s));
  }
}

void readHmd(const JsonObject& root, Display& d) {
  const JsonObject h = root.object("hmd", {"ipd", "pixels", "left_eye", "right_eye"});
  HmdOptics o;
  o.ipd = static_cast<float>(h.number("ipd", 0.04, 0.09));
  o.leftEye = readFov(h.object("left_eye", {"fov_deg"}));
  o.rightEye = readFov(h.object("right_eye", {"fov_deg"}));
  Screen s;
  s.name = "hmd";
  std::tie(s.width, s.height) = readPixels(h, "at " + h.at("pixels"));
  s.stereo = readMode(root.object("stereo", {"mode", "eye_separation", "swap_eyes"}), "mode",
                      StereoMode::SideBySide);
  if (s.stereo == StereoMode::Mono)
    root.fail(root.at("stereo") + "/mode", "an HMD shows both eyes; \"mono\" is not possible");
  readOutput(root, s);
  d.eyeSeparation = o.ipd;
  d.hmd = o;
  d.screens.push_back(std::move(s));
}

void readDesktop(const JsonObject& root, Display& d) {
  const std::string through = root.text("through");
  const auto base = std::filesystem::path(d.file).parent_path();
  d.through = (base / through).string();
  if (std::filesystem::path(d.through).extension() == std::filesystem::path(d.file).extension() &&
      std::filesystem::weakly_canonical(d.through) == std::filesystem::weakly_canonical(d.file))
    root.fail(root.at("through"), "a desktop display cannot look through itself");
  Display inner = loadDisplay(d.through);
  if (inner.type == DisplayType::Desktop)
    root.fail(root.at("through"), "\"" + through + "\" is itself a desktop display; name a CAVE or HMD file");
  if (inner.type == DisplayType::OpenXr)
    root.fail(root.at("through"), "\"" + through + "\" is an OpenXR display (the runtime shows it); name a CAVE or HMD file");
  if (root.has("wall")) {
    const std::string wall = root.text("wall");
    const Screen* s = inner.screen(wall);
    if (!s) {
      std::string names;
      for (const auto& x : inner.screens) names += (names.empty() ? "" : ", ") + x.name;
      root.fail(root.at("wall"), "\"" + through + "\" has no wall \"" + wall + "\"; it has: " + names);
    }
    inner.screens = {*s};
  }
  const JsonObject stereo = root.object("stereo", {"mode", "eye_separation", "swap_eyes"});
  const StereoMode mode = readMode(stereo, "mode", StereoMode::Mono);
  if (inner.hmd && mode == StereoMode::Mono)
    root.fail(root.at("stereo") + "/mode", "a desktop window through an HMD shows both eyes; \"mono\" is not possible");
  const JsonObject window = root.object("window", {"size", "position", "screen", "fullscreen"});
  d.windowSize = window.integerPair("size", 16, kMaxPixels, std::pair{1280, 720});
  WindowPlacement placement;
  std::tie(placement.x, placement.y) = window.integerPair("position", -65536, 65536, std::pair{0, 0});
  placement.screen = window.integer("screen", 0, 64, 0);
  placement.fullscreen = window.boolean("fullscreen", false);
  d.screens = inner.screens;
  for (auto& s : d.screens) {
    s.stereo = mode;
    s.window = placement;
  }
  d.hmd = inner.hmd;
  d.eyeSeparation = stereo.has("eye_separation") ? d.eyeSeparation : inner.eyeSeparation;
  d.near = inner.near;
  d.far = inner.far;
}

}  // namespace

const char* stereoModeName(StereoMode mode) {
  for (const auto& m : kModes)
    if (m.mode == mode) return m.word;
  return "?";
}

std::optional<StereoMode> parseStereoMode(const std::string& word) {
  for (const auto& m : kModes)
    if (word == m.word) return m.mode;
  return std::nullopt;
}

const std::vector<std::string>& stereoModeWords() {
  static const std::vector<std::string> words = [] {
    std::vector<std::string> w;
    for (const auto& m : kModes) w.emplace_back(m.word);
    return w;
  }();
  return words;
}

std::vector<Eye> eyesOf(StereoMode mode) {
  if (mode == StereoMode::Mono) return {Eye::Centre};
  return {Eye::Left, Eye::Right};
}

const Screen* Display::screen(const std::string& wanted) const {
  for (const auto& s : screens)
    if (s.name == wanted) return &s;
  return nullptr;
}

Display parseDisplayJson(const std::string& text, const std::string& file) {
  const json root = detail::parseJsonText(text, file);
  const JsonObject o(root, "", file,
                     {"version", "type", "name", "description", "stereo", "clip", "walls", "hmd", "output",
                      "through", "wall", "window", "openxr"});
  o.integer("version", 1, 1);
  Display d;
  d.file = file;
  const std::string type = o.word("type", {"cave", "hmd", "desktop", "openxr"});
  readCommon(o, d);
  auto only = [&](std::initializer_list<const char*> keys, const char* forType) {
    for (const char* k : keys)
      if (o.has(k)) o.fail(o.at(k), std::string("not used by a display of type \"") + forType + "\"");
  };
  if (type == "openxr") {
    d.type = DisplayType::OpenXr;
    only({"walls", "hmd", "output", "through", "wall", "window", "stereo"}, "openxr");
    const JsonObject x = o.object("openxr", {"reference_space", "pixel_scale"});
    OpenXrDisplay xr;
    if (x.has("reference_space")) xr.preferStage = x.word("reference_space", {"stage", "local"}) == "stage";
    if (x.has("pixel_scale")) xr.pixelScale = x.number("pixel_scale", 0.1, 4.0);
    d.openxr = xr;
    return d;
  }
  only({"openxr"}, type.c_str());
  if (type == "cave") {
    d.type = DisplayType::Cave;
    only({"hmd", "output", "through", "wall", "window"}, "cave");
    readCave(o, d);
  } else if (type == "hmd") {
    d.type = DisplayType::Hmd;
    only({"walls", "through", "wall", "window"}, "hmd");
    readHmd(o, d);
  } else {
    d.type = DisplayType::Desktop;
    only({"walls", "hmd", "output", "clip"}, "desktop");
    readDesktop(o, d);
  }
  return d;
}

Display parsePvx(const std::string& text, const std::string& file) {
  const detail::XmlElement root = detail::parseXml(text, file);
  if (root.name != "pvx") throw ConfigError(file, "line " + std::to_string(root.line), "expected a <pvx> document, found <" + root.name + ">");
  Display d;
  d.file = file;
  d.name = std::filesystem::path(file).stem().string();
  d.description = "ParaView display file " + std::filesystem::path(file).filename().string();
  d.type = DisplayType::Cave;
  std::set<std::string> names;
  for (const auto& process : root.children) {
    if (process.name != "Process") continue;
    for (const auto& e : process.children) {
      const std::string line = "line " + std::to_string(e.line);
      if (e.name == "EyeSeparation") {
        d.eyeSeparation = static_cast<float>(detail::xmlNumber(e, "Value", file));
        if (!(d.eyeSeparation >= 0.0f && d.eyeSeparation <= 0.5f))
          throw ConfigError(file, line, "EyeSeparation Value out of range; expected 0 to 0.5 m");
        continue;
      }
      if (e.name != "Machine") continue;
      Screen s;
      s.name = e.attribute("Name").value_or("screen");
      for (char& c : s.name)
        if (c == '/' || c == '\\' || c == ' ' || c == ':') c = '-';
      for (int n = 2; names.count(s.name); ++n) s.name = e.attribute("Name").value_or("screen") + "-" + std::to_string(n);
      names.insert(s.name);
      const std::string place = screenPlace("Machine", s.name, line);
      if (!e.attribute("LowerLeft") || !e.attribute("LowerRight") ||
          (!e.attribute("UpperRight") && !e.attribute("UpperLeft")))
        throw ConfigError(file, place, "needs LowerLeft, LowerRight and UpperRight corners");
      ScreenCorners c;
      c.lowerLeft = detail::xmlVector3(e, "LowerLeft", file);
      c.lowerRight = detail::xmlVector3(e, "LowerRight", file);
      c.upperLeft = e.attribute("UpperRight")
                        ? Eigen::Vector3f(c.lowerLeft + detail::xmlVector3(e, "UpperRight", file) - c.lowerRight)
                        : detail::xmlVector3(e, "UpperLeft", file);
      checkRectangle(c, file, place);
      s.corners = c;
      // Geometry="WxH+X+Y" gives the pixels and the window's place; without it, 1080 rows at the wall's
      // aspect ratio.
      const float aspect = (c.lowerRight - c.lowerLeft).norm() / (c.upperLeft - c.lowerLeft).norm();
      s.height = 1080;
      s.width = std::max(1, static_cast<int>(std::lround(1080.0f * aspect)));
      if (const auto g = e.attribute("Geometry")) {
        int w = 0, h = 0, x = 0, y = 0;
        char sx = '+', sy = '+';
        const int n = std::sscanf(g->c_str(), "%dx%d%c%d%c%d", &w, &h, &sx, &x, &sy, &y);
        if (n != 2 && n != 6) throw ConfigError(file, place, "Geometry \"" + *g + "\": expected WIDTHxHEIGHT+X+Y");
        checkPixels(w, h, file, place);
        s.width = w;
        s.height = h;
        WindowPlacement p;
        p.x = sx == '-' ? -x : x;
        p.y = sy == '-' ? -y : y;
        p.fullscreen = e.attribute("FullScreen").value_or("0") == "1";
        s.window = p;
      }
      s.stereo = StereoMode::Separate;
      d.screens.push_back(std::move(s));
    }
  }
  if (d.screens.empty()) throw ConfigError(file, "", "no <Machine> with corners in any <Process>");
  return d;
}

Display loadDisplay(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path, "", "cannot open the display file");
  std::stringstream text;
  text << in.rdbuf();
  const std::string ext = std::filesystem::path(path).extension().string();
  if (ext == ".pvx") return parsePvx(text.str(), path);
  if (ext == ".json") return parseDisplayJson(text.str(), path);
  throw ConfigError(path, "", "unknown display file type \"" + ext + "\"; expected .json or .pvx");
}

void setStereoMode(Display& display, StereoMode mode) {
  for (auto& s : display.screens) {
    if (!s.corners && mode == StereoMode::Mono)
      throw ConfigError(display.file, "screen \"" + s.name + "\"", "an HMD shows both eyes; \"mono\" is not possible");
    s.stereo = mode;
  }
}

DisplayViews displayViews(const Display& d, const Pose& head) {
  DisplayViews out;
  for (int i = 0; i < static_cast<int>(d.screens.size()); ++i) {
    const Screen& s = d.screens[static_cast<std::size_t>(i)];
    for (const Eye eye : eyesOf(s.stereo)) {
      Eye at = eye;  // whose position fills this image
      if (d.swapEyes && eye != Eye::Centre) at = eye == Eye::Left ? Eye::Right : Eye::Left;
      const Eigen::Vector3f p = eyePosition(head, at, d.eyeSeparation);
      if (s.corners) {
        if (auto v = screenEyeView(*s.corners, p))
          out.views.push_back({i, eye, *v});
        else
          out.skipped.push_back({i, eye, s.corners->distance(p)});
      } else {
        const FovAngles& fov = at == Eye::Right ? d.hmd->rightEye : d.hmd->leftEye;
        out.views.push_back({i, eye, hmdEyeView({p, head.orientation}, fov)});
      }
    }
  }
  return out;
}

FrameViews frameViews(const Display& d, const DisplayViews& views, const Eigen::Matrix4f& trackerFromWorld) {
  FrameViews out;
  for (const auto& v : views.views) {
    const Screen& s = d.screens[static_cast<std::size_t>(v.screen)];
    render::View r = renderView(v.view, trackerFromWorld, d.near, d.far);
    r.viewport = {0, 0, s.width, s.height};
    r.target = static_cast<int>(out.targets.size());
    out.targets.push_back({s.width, s.height});
    out.views.push_back(r);
  }
  return out;
}

}  // namespace mpscave::vr
