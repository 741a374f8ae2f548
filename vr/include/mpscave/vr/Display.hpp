#pragma once
// Display configurations: CAVE walls (corners in tracker space), HMD eyes (OpenXR's four angles), and
// desktop windows looking through either. Read from the project's JSON (assets/displays/) or ParaView's
// .pvx files; checked when read, with errors naming the file and the wall.

#include <optional>
#include <string>
#include <vector>

#include "mpscave/vr/Pose.hpp"
#include "mpscave/vr/Projection.hpp"

namespace mpscave::vr {

enum class DisplayType { Cave, Hmd, Desktop, OpenXr };

/// A live HMD through OpenXR (type "openxr"): the runtime gives the eyes' poses, fields of view and
/// image sizes; the file chooses the space and scales the images.
struct OpenXrDisplay {
  bool preferStage = true;  ///< "reference_space": "stage" (falls back to local) or "local"
  double pixelScale = 1.0;  ///< of the runtime's recommended size
};

/// What one screen's output shows of its two eye images.
enum class StereoMode {
  Mono,             ///< one image from the head's centre
  Separate,         ///< one image per eye (two projectors, two files)
  SideBySide,       ///< left | right in one image of twice the width
  TopBottom,        ///< left over right in one image of twice the height
  FrameSequential,  ///< left, right, left, ... (quad-buffered in a window; alternate files off-screen)
  Anaglyph,         ///< red (left) and cyan (right) in one image, for checks on a normal screen
};
const char* stereoModeName(StereoMode mode);
std::optional<StereoMode> parseStereoMode(const std::string& word);
const std::vector<std::string>& stereoModeWords();
/// The eyes a mode renders: {Centre} for mono, {Left, Right} otherwise.
std::vector<Eye> eyesOf(StereoMode mode);

/// Where a screen's window goes (used by window modes; off-screen output ignores it).
struct WindowPlacement {
  int x = 0, y = 0;
  int screen = 0;
  bool fullscreen = true;
};

/// One output: a CAVE wall, or the HMD's eye pair.
struct Screen {
  std::string name;
  int width = 0, height = 0;  ///< pixels (per eye)
  StereoMode stereo = StereoMode::Separate;
  /// Off-screen file name; {screen}, {eye} and {frame} are replaced ({frame} with 5 digits).
  std::string filePattern = "{screen}_{eye}_{frame}.png";
  std::optional<WindowPlacement> window;
  std::optional<ScreenCorners> corners;  ///< walls only
};

struct HmdOptics {
  FovAngles leftEye, rightEye;
  float ipd = 0.063f;  ///< m
};

struct Display {
  std::string file;  ///< where it was read from
  std::string name;
  std::string description;
  DisplayType type = DisplayType::Cave;
  std::vector<Screen> screens;   ///< CAVE: the walls; HMD: one screen named "hmd" (per-eye size)
  std::optional<HmdOptics> hmd;  ///< HMD only
  std::optional<OpenXrDisplay> openxr;  ///< OpenXR only (no screens: the runtime has the eyes)
  float eyeSeparation = 0.064f;  ///< m; HMD: the IPD
  bool swapEyes = false;
  float near = 0.05f, far = 500.0f;  ///< m
  /// Desktop: the window's size; the screens are those of the display it looks through.
  std::optional<std::pair<int, int>> windowSize;
  std::string through;  ///< desktop: the display file it looks through

  const Screen* screen(const std::string& name) const;
};

/// Reads a display file: .json (the project's format) or .pvx (ParaView). Throws ConfigError naming
/// the file and the place (JSON pointer, line, wall).
Display loadDisplay(const std::string& path);
Display parseDisplayJson(const std::string& text, const std::string& file);
Display parsePvx(const std::string& text, const std::string& file);

/// The same display with every screen's stereo mode set (a command-line override).
void setStereoMode(Display& display, StereoMode mode);

struct PlannedView {
  int screen = 0;
  Eye eye = Eye::Centre;  ///< the image this view fills (with swapEyes, the other eye's position)
  EyeView view;
};
struct SkippedView {
  int screen = 0;
  Eye eye = Eye::Centre;
  float distance = 0.0f;  ///< the eye's signed distance in front of the wall's plane, m
};
struct DisplayViews {
  std::vector<PlannedView> views;
  std::vector<SkippedView> skipped;  ///< walls the eye is on or behind: not drawn this frame
};

/// Every view the display needs for one head pose (tracker space).
DisplayViews displayViews(const Display& display, const Pose& head);

/// What the renderer draws for those views: each into its own target of its screen's size, seen from
/// the world through `trackerFromWorld` (the inverse navigation transform).
struct FrameViews {
  std::vector<render::View> views;
  std::vector<render::TargetSize> targets;
};
FrameViews frameViews(const Display& display, const DisplayViews& views, const Eigen::Matrix4f& trackerFromWorld);

}  // namespace mpscave::vr
