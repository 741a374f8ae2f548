#pragma once
// Off-screen output of a display: per frame one PNG per screen per eye, the packed stereo image the
// screen's mode asks for (side-by-side, top-bottom, anaglyph; frame-sequential as an alternating
// sequence), and for CAVEs the walls unfolded into one picture (a cross for a cube) per eye.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "mpscave/render/Image.hpp"
#include "mpscave/vr/Display.hpp"

namespace mpscave::vr {

render::Image sideBySide(const render::Image& left, const render::Image& right);
render::Image topBottom(const render::Image& top, const render::Image& bottom);
/// Red from the left eye's luminance, green and blue from the right eye (half-colour anaglyph).
render::Image anaglyph(const render::Image& left, const render::Image& right);

/// What a window shows of a screen's eye images: mono the centre eye; separate and side-by-side the eyes
/// side by side (a window spanning two projector outputs); top-bottom and anaglyph packed; frame-sequential
/// without quad-buffer the left eye on even frames and the right on odd ones.
render::Image windowImage(StereoMode mode, const render::Image* left, const render::Image* right,
                          const render::Image* centre, int frame);

/// The walls laid flat: each wall's corners in the layout plane (metres, y up), walls that share an edge
/// with a placed wall folded out about that edge (so a cube CAVE becomes a cross around its first wall);
/// walls with no shared edge are put in a row below.
struct UnfoldedWall {
  int screen = 0;
  Eigen::Vector2f lowerLeft, lowerRight, upperLeft;
};
struct UnfoldedLayout {
  std::vector<UnfoldedWall> walls;
  Eigen::Vector2f min = Eigen::Vector2f::Zero(), max = Eigen::Vector2f::Zero();
};
UnfoldedLayout unfoldWalls(const Display& display);

/// Draws the screens' images (nullptr: left dark) into the layout, at most `maxSide` pixels on the
/// longer side, never more pixels per metre than the sharpest wall has.
render::Image drawUnfolded(const UnfoldedLayout& layout, const std::vector<const render::Image*>& screenImages,
                           int maxSide = 2048);

/// The file name of a screen's image: the pattern with {screen}, {eye} and {frame} (5 digits) filled in.
std::string outputFileName(const Screen& screen, const std::string& eye, int frame);

/// Writes the frames of one display into a folder.
class OffscreenWriter {
 public:
  OffscreenWriter(const Display& display, std::string folder);
  /// `images[i]` is the image of `views.views[i]`. Skipped views are written black (the wall shows
  /// nothing this frame). Returns the paths written.
  std::vector<std::string> write(int frame, const DisplayViews& views, const std::vector<render::Image>& images);

 private:
  const Display& display_;
  std::string folder_;
  UnfoldedLayout layout_;
};

}  // namespace mpscave::vr
