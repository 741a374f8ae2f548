#pragma once
// The navigation transform: where tracker space (the CAVE's floor, the HMD's stage) sits in the scene.
// The scene file gives the viewer's start; a wand's joystick or the keyboard moves and turns it.

#include <Eigen/Core>

#include "mpscave/vr/Tracking.hpp"

namespace mpscave::vr {

enum class WorldUp { Y, Z };

struct NavigationSettings {
  float speed = 1.5f;       ///< m/s at full joystick deflection
  float turnRate = 45.0f;   ///< degrees/s at full deflection
  float deadZone = 0.1f;    ///< joystick deflections below this are ignored
};

class Navigation {
 public:
  /// Tracker origin at `position` in the world, the tracker's forward (-z) turned to `heading` radians
  /// about the world's up (0: the world's +y for z-up scenes, -z for y-up scenes).
  Navigation(Eigen::Vector3f position, float heading, WorldUp up);
  /// The viewer standing at `position` (on the floor) facing `lookAt` (only its horizontal direction).
  static Navigation lookingAt(const Eigen::Vector3f& position, const Eigen::Vector3f& lookAt, WorldUp up);

  Eigen::Matrix4f worldFromTracker() const;
  Eigen::Matrix4f trackerFromWorld() const;
  Eigen::Vector3f toWorld(const Eigen::Vector3f& trackerPoint) const;
  Eigen::Vector3f position() const { return position_; }
  float heading() const { return heading_; }
  WorldUp up() const { return up_; }

  /// Flystick: the joystick's y moves along the wand's pointing direction (kept level), x turns about
  /// the tracker's vertical axis through the head.
  void fly(const WandState& wand, const Eigen::Vector3f& headInTracker, double dt, const NavigationSettings& s);
  /// Keyboard: forward (tracker -z), right (tracker +x) and turn (left positive), each -1..1.
  void move(float forward, float right, float turn, double dt, const NavigationSettings& s);

 private:
  void translateTracker(const Eigen::Vector3f& trackerDelta);
  void turnAbout(const Eigen::Vector3f& trackerPivot, float angle);
  Eigen::Vector3f position_;
  float heading_;
  WorldUp up_;
};

}  // namespace mpscave::vr
