#include "mpscave/vr/Offscreen.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>

#include <Eigen/Dense>

namespace mpscave::vr {

namespace {

void copyInto(render::Image& dst, const render::Image& src, int x0, int y0) {
  for (int y = 0; y < src.height; ++y)
    std::copy_n(src.pixel(0, y), static_cast<std::size_t>(src.width) * 4, dst.pixel(x0, y0 + y));
}

void checkSameSize(const render::Image& a, const render::Image& b) {
  if (a.width != b.width || a.height != b.height) throw std::invalid_argument("stereo packing: eye images differ in size");
}

Eigen::Vector2f perpendicular(const Eigen::Vector2f& v) { return {-v.y(), v.x()}; }

}  // namespace

render::Image sideBySide(const render::Image& left, const render::Image& right) {
  checkSameSize(left, right);
  render::Image out(2 * left.width, left.height);
  copyInto(out, left, 0, 0);
  copyInto(out, right, left.width, 0);
  return out;
}

render::Image topBottom(const render::Image& top, const render::Image& bottom) {
  checkSameSize(top, bottom);
  render::Image out(top.width, 2 * top.height);
  copyInto(out, top, 0, 0);
  copyInto(out, bottom, 0, top.height);
  return out;
}

render::Image anaglyph(const render::Image& left, const render::Image& right) {
  checkSameSize(left, right);
  render::Image out(left.width, left.height);
  for (std::size_t i = 0; i < out.rgba.size(); i += 4) {
    const float luminance = 0.299f * left.rgba[i] + 0.587f * left.rgba[i + 1] + 0.114f * left.rgba[i + 2];
    out.rgba[i] = static_cast<std::uint8_t>(std::min(255.0f, luminance + 0.5f));
    out.rgba[i + 1] = right.rgba[i + 1];
    out.rgba[i + 2] = right.rgba[i + 2];
    out.rgba[i + 3] = 255;
  }
  return out;
}

render::Image windowImage(StereoMode mode, const render::Image* left, const render::Image* right,
                          const render::Image* centre, int frame) {
  if (mode == StereoMode::Mono) {
    if (!centre) throw std::invalid_argument("windowImage: mono needs the centre eye");
    return *centre;
  }
  if (!left || !right) throw std::invalid_argument("windowImage: stereo needs both eyes");
  switch (mode) {
    case StereoMode::TopBottom:
      return topBottom(*left, *right);
    case StereoMode::Anaglyph:
      return anaglyph(*left, *right);
    case StereoMode::FrameSequential:
      return frame % 2 == 0 ? *left : *right;
    default:
      return sideBySide(*left, *right);
  }
}

UnfoldedLayout unfoldWalls(const Display& d) {
  UnfoldedLayout layout;
  struct Placed {
    int screen;
    Eigen::Vector3f corner3[4];  // LL, LR, UR, UL in tracker space
    Eigen::Vector2f corner2[4];
  };
  std::vector<Placed> placed;
  std::vector<int> waiting;
  for (int i = 0; i < static_cast<int>(d.screens.size()); ++i)
    if (d.screens[static_cast<std::size_t>(i)].corners) waiting.push_back(i);
  if (waiting.empty()) return layout;

  auto corners3 = [&](int i, Eigen::Vector3f (&c)[4]) {
    const ScreenCorners& s = *d.screens[static_cast<std::size_t>(i)].corners;
    c[0] = s.lowerLeft;
    c[1] = s.lowerRight;
    c[2] = s.lowerRight + (s.upperLeft - s.lowerLeft);
    c[3] = s.upperLeft;
  };
  const float tolerance = 0.01f;  // m: corners this close are the same corner
  auto placeFirst = [&](int i, const Eigen::Vector2f& origin) {
    Placed p;
    p.screen = i;
    corners3(i, p.corner3);
    const float w = (p.corner3[1] - p.corner3[0]).norm(), h = (p.corner3[3] - p.corner3[0]).norm();
    p.corner2[0] = origin;
    p.corner2[1] = origin + Eigen::Vector2f(w, 0);
    p.corner2[2] = origin + Eigen::Vector2f(w, h);
    p.corner2[3] = origin + Eigen::Vector2f(0, h);
    placed.push_back(p);
  };
  placeFirst(waiting.front(), Eigen::Vector2f::Zero());
  waiting.erase(waiting.begin());

  // Breadth first: fold each wall that shares an edge with a placed wall out about that edge.
  while (!waiting.empty()) {
    bool progress = false;
    for (std::size_t k = 0; k < waiting.size() && !progress; ++k) {
      Placed q;
      q.screen = waiting[k];
      corners3(q.screen, q.corner3);
      for (const Placed& p : placed) {
        for (int e = 0; e < 4 && !progress; ++e) {
          const Eigen::Vector3f& a = p.corner3[e];
          const Eigen::Vector3f& b = p.corner3[(e + 1) % 4];
          int ia = -1, ib = -1;
          for (int c = 0; c < 4; ++c) {
            if ((q.corner3[c] - a).norm() < tolerance) ia = c;
            if ((q.corner3[c] - b).norm() < tolerance) ib = c;
          }
          if (ia < 0 || ib < 0) continue;
          // 2D frame of the shared edge; the new wall goes to the side away from p's centre.
          const Eigen::Vector2f a2 = p.corner2[e], b2 = p.corner2[(e + 1) % 4];
          const Eigen::Vector2f along = (b2 - a2).normalized();
          Eigen::Vector2f side = perpendicular(along);
          const Eigen::Vector2f centre = 0.25f * (p.corner2[0] + p.corner2[1] + p.corner2[2] + p.corner2[3]);
          if (side.dot(centre - a2) > 0.0f) side = -side;
          const Eigen::Vector3f along3 = (b - a).normalized();
          for (int c = 0; c < 4; ++c) {
            const Eigen::Vector3f r = q.corner3[c] - a;
            const float t = r.dot(along3);
            const float s = (r - t * along3).norm();
            q.corner2[c] = a2 + t * along + s * side;
          }
          progress = true;
        }
        if (progress) break;
      }
      if (progress) {
        placed.push_back(q);
        waiting.erase(waiting.begin() + static_cast<std::ptrdiff_t>(k));
      }
    }
    if (!progress) {  // no shared edge: start a row below everything placed so far
      Eigen::Vector2f lo(1e30f, 1e30f), hi(-1e30f, -1e30f);
      for (const auto& p : placed)
        for (const auto& c : p.corner2) {
          lo = lo.cwiseMin(c);
          hi = hi.cwiseMax(c);
        }
      const ScreenCorners& s = *d.screens[static_cast<std::size_t>(waiting.front())].corners;
      const float h = (s.upperLeft - s.lowerLeft).norm();
      placeFirst(waiting.front(), Eigen::Vector2f(lo.x(), lo.y() - 0.1f * (hi.y() - lo.y()) - h));
      waiting.erase(waiting.begin());
    }
  }
  layout.min = Eigen::Vector2f(1e30f, 1e30f);
  layout.max = -layout.min;
  for (const auto& p : placed) {
    layout.walls.push_back({p.screen, p.corner2[0], p.corner2[1], p.corner2[3]});
    for (const auto& c : p.corner2) {
      layout.min = layout.min.cwiseMin(c);
      layout.max = layout.max.cwiseMax(c);
    }
  }
  return layout;
}

render::Image drawUnfolded(const UnfoldedLayout& layout, const std::vector<const render::Image*>& images,
                           int maxSide) {
  const Eigen::Vector2f extent = layout.max - layout.min;
  if (layout.walls.empty() || extent.minCoeff() <= 0.0f) return {};
  float perMetre = 0.0f;
  for (const auto& w : layout.walls) {
    const render::Image* im = images[static_cast<std::size_t>(w.screen)];
    if (im) perMetre = std::max(perMetre, im->width / (w.lowerRight - w.lowerLeft).norm());
  }
  if (perMetre <= 0.0f) perMetre = 100.0f;
  perMetre = std::min(perMetre, static_cast<float>(maxSide) / extent.maxCoeff());
  const int width = std::max(1, static_cast<int>(std::ceil(extent.x() * perMetre)));
  const int height = std::max(1, static_cast<int>(std::ceil(extent.y() * perMetre)));
  render::Image out(width, height);
  for (std::size_t i = 0; i < out.rgba.size(); i += 4) {
    out.rgba[i] = out.rgba[i + 1] = out.rgba[i + 2] = 24;
    out.rgba[i + 3] = 255;
  }
  for (const auto& w : layout.walls) {
    const render::Image* im = images[static_cast<std::size_t>(w.screen)];
    const Eigen::Vector2f u = w.lowerRight - w.lowerLeft, v = w.upperLeft - w.lowerLeft;
    Eigen::Matrix2f m;
    m.col(0) = u;
    m.col(1) = v;
    const Eigen::Matrix2f inv = m.inverse();
    Eigen::Vector2f lo = w.lowerLeft.cwiseMin(w.lowerRight).cwiseMin(w.upperLeft).cwiseMin(w.lowerRight + v);
    Eigen::Vector2f hi = w.lowerLeft.cwiseMax(w.lowerRight).cwiseMax(w.upperLeft).cwiseMax(w.lowerRight + v);
    const int x0 = std::max(0, static_cast<int>((lo.x() - layout.min.x()) * perMetre));
    const int x1 = std::min(width, static_cast<int>(std::ceil((hi.x() - layout.min.x()) * perMetre)));
    const int y0 = std::max(0, static_cast<int>((layout.max.y() - hi.y()) * perMetre));
    const int y1 = std::min(height, static_cast<int>(std::ceil((layout.max.y() - lo.y()) * perMetre)));
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const Eigen::Vector2f p(layout.min.x() + (x + 0.5f) / perMetre, layout.max.y() - (y + 0.5f) / perMetre);
        const Eigen::Vector2f st = inv * (p - w.lowerLeft);
        if (st.x() < 0.0f || st.x() >= 1.0f || st.y() < 0.0f || st.y() >= 1.0f) continue;
        std::uint8_t* o = out.pixel(x, y);
        if (!im) {
          o[0] = o[1] = o[2] = 0;
          continue;
        }
        const int sx = std::min(im->width - 1, static_cast<int>(st.x() * im->width));
        const int sy = std::min(im->height - 1, static_cast<int>((1.0f - st.y()) * im->height));
        const std::uint8_t* s = im->pixel(sx, sy);
        o[0] = s[0];
        o[1] = s[1];
        o[2] = s[2];
      }
  }
  return out;
}

std::string outputFileName(const Screen& screen, const std::string& eye, int frame) {
  char digits[16];
  std::snprintf(digits, sizeof digits, "%05d", frame);
  std::string name = screen.filePattern;
  auto replace = [&](const std::string& key, const std::string& value) {
    for (std::size_t at = name.find(key); at != std::string::npos; at = name.find(key, at + value.size()))
      name.replace(at, key.size(), value);
  };
  replace("{screen}", screen.name);
  replace("{wall}", screen.name);
  replace("{eye}", eye);
  replace("{frame}", digits);
  return name;
}

OffscreenWriter::OffscreenWriter(const Display& display, std::string folder)
    : display_(display), folder_(std::move(folder)), layout_(unfoldWalls(display)) {
  std::filesystem::create_directories(folder_);
}

std::vector<std::string> OffscreenWriter::write(int frame, const DisplayViews& views,
                                                const std::vector<render::Image>& images) {
  if (images.size() != views.views.size()) throw std::invalid_argument("OffscreenWriter: one image per view");
  std::vector<std::string> written;
  auto save = [&](const render::Image& image, const std::string& name) {
    const std::string path = (std::filesystem::path(folder_) / name).string();
    render::writePng(image, path);
    written.push_back(path);
  };
  // Each screen's eye images; a skipped eye is a black image of the screen's size.
  std::map<std::pair<int, Eye>, const render::Image*> byEye;
  for (std::size_t i = 0; i < views.views.size(); ++i) byEye[{views.views[i].screen, views.views[i].eye}] = &images[i];
  std::vector<render::Image> blacks;
  blacks.reserve(views.skipped.size());
  for (const auto& s : views.skipped) {
    const Screen& screen = display_.screens[static_cast<std::size_t>(s.screen)];
    blacks.emplace_back(screen.width, screen.height);
    for (std::size_t i = 3; i < blacks.back().rgba.size(); i += 4) blacks.back().rgba[i] = 255;
    byEye[{s.screen, s.eye}] = &blacks.back();
  }
  for (int i = 0; i < static_cast<int>(display_.screens.size()); ++i) {
    const Screen& screen = display_.screens[static_cast<std::size_t>(i)];
    for (const Eye eye : eyesOf(screen.stereo)) save(*byEye.at({i, eye}), outputFileName(screen, eyeName(eye), frame));
    if (screen.stereo == StereoMode::Mono || screen.stereo == StereoMode::Separate) continue;
    const render::Image& l = *byEye.at({i, Eye::Left});
    const render::Image& r = *byEye.at({i, Eye::Right});
    switch (screen.stereo) {
      case StereoMode::SideBySide:
        save(sideBySide(l, r), outputFileName(screen, "side-by-side", frame));
        break;
      case StereoMode::TopBottom:
        save(topBottom(l, r), outputFileName(screen, "top-bottom", frame));
        break;
      case StereoMode::Anaglyph:
        save(anaglyph(l, r), outputFileName(screen, "anaglyph", frame));
        break;
      case StereoMode::FrameSequential:  // what a frame-sequential projector receives: left, right, ...
        save(l, outputFileName(screen, "sequential", 2 * frame));
        save(r, outputFileName(screen, "sequential", 2 * frame + 1));
        break;
      default:
        break;
    }
  }
  if (!layout_.walls.empty() && display_.type != DisplayType::Hmd) {
    std::vector<Eye> eyes;  // the eyes every screen has (mono screens: the centre)
    for (const auto& s : display_.screens)
      for (const Eye e : eyesOf(s.stereo))
        if (std::find(eyes.begin(), eyes.end(), e) == eyes.end()) eyes.push_back(e);
    for (const Eye eye : eyes) {
      std::vector<const render::Image*> per(display_.screens.size(), nullptr);
      for (int i = 0; i < static_cast<int>(per.size()); ++i) {
        const auto it = byEye.find({i, eye});
        per[static_cast<std::size_t>(i)] = it != byEye.end() ? it->second : nullptr;
      }
      char name[64];
      std::snprintf(name, sizeof name, "unfolded_%s_%05d.png", eyeName(eye), frame);
      save(drawUnfolded(layout_, per), name);
    }
  }
  return written;
}

}  // namespace mpscave::vr
