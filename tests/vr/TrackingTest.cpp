// Tracking sources other than DTrack: scripted paths, the recorder and replay, the head guard's hold and
// fallback, tracking specifications, and the navigation transform.

#include <gtest/gtest.h>

#include "VrTestSupport.hpp"
#include "mpscave/vr/Errors.hpp"
#include "mpscave/vr/Navigation.hpp"
#include "mpscave/vr/Tracking.hpp"

namespace mpscave::vr {
namespace {

std::vector<Keyframe> twoKeys() {
  Keyframe a, b;
  a.time = 1.0;
  a.pose.position = {0, 1.6f, 0};
  b.time = 3.0;
  b.pose.position = {1, 1.6f, -1};
  b.pose.orientation = yawPitchRoll(90, 0, 0);
  return {a, b};
}

TEST(Tracking, LinearPathInterpolatesAndHoldsAtTheEnds) {
  PathSource path(twoKeys(), PathSource::Interpolation::Linear, false);
  EXPECT_TRUE(path.at(0.0).position.isApprox(Eigen::Vector3f(0, 1.6f, 0)));
  EXPECT_TRUE(path.at(2.0).position.isApprox(Eigen::Vector3f(0.5f, 1.6f, -0.5f)));
  EXPECT_TRUE(path.at(2.0).orientation.isApprox(yawPitchRoll(45, 0, 0), 1e-5f));
  EXPECT_TRUE(path.at(9.0).position.isApprox(Eigen::Vector3f(1, 1.6f, -1)));
  const TrackingSample s = path.poll(2.0);
  ASSERT_TRUE(s.head);
  EXPECT_DOUBLE_EQ(s.headTime, 2.0);
  PathSource looped(twoKeys(), PathSource::Interpolation::Linear, true);
  EXPECT_TRUE(looped.at(4.0).position.isApprox(looped.at(2.0).position, 1e-5f));
}

TEST(Tracking, SmoothPathPassesThroughEveryKeyframe) {
  auto keys = twoKeys();
  Keyframe c;
  c.time = 4.0;
  c.pose.position = {2, 1.5f, -1};
  keys.push_back(c);
  PathSource path(keys, PathSource::Interpolation::Smooth, false);
  for (const auto& k : keys) EXPECT_TRUE(path.at(k.time).position.isApprox(k.pose.position, 1e-5f));
  EXPECT_FALSE(path.at(2.0).position.isApprox(PathSource(keys, PathSource::Interpolation::Linear, false).at(2.0).position, 1e-3f));
}

TEST(Tracking, PathFilesLoadFromJsonAndCsvAndBadOnesNameTheLine) {
  const auto dir = test::scratch("paths");
  const auto json = test::writeFile(dir / "walk.json", R"({"version": 1, "interpolation": "linear", "keyframes": [
      {"time": 0, "position": [0, 1.6, 0]}, {"time": 2, "position": [0, 1.6, -1], "yaw_pitch_roll": [30, 0, 0]}]})");
  EXPECT_TRUE(PathSource::load(json)->at(1.0).position.isApprox(Eigen::Vector3f(0, 1.6f, -0.5f)));
  const auto csv = test::writeFile(dir / "walk.csv", "time,x,y,z,yaw,pitch,roll\n0,0,1.6,0,0,0,0\n2,1,1.6,0,0,0,0\n");
  EXPECT_TRUE(PathSource::load(csv)->at(1.0).position.isApprox(Eigen::Vector3f(0.5f, 1.6f, 0)));
  const auto bad = test::writeFile(dir / "bad.csv", "time,x,y,z,yaw,pitch,roll\n0,0,1.6,0,0,0,0\n1,0,up,0,0,0,0\n");
  try {
    PathSource::load(bad);
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv: line 3"), std::string::npos) << e.what();
  }
  const auto order = test::writeFile(dir / "order.json", R"({"version": 1, "keyframes": [
      {"time": 1, "position": [0, 1.6, 0]}, {"time": 1, "position": [0, 1.6, -1]}]})");
  EXPECT_THROW(PathSource::load(order), ConfigError);
}

TEST(Tracking, ARecordedSourceReplaysTheSamePoses) {
  const auto dir = test::scratch("record");
  const std::string log = (dir / "head.csv").string();
  std::vector<TrackingSample> live;
  {
    RecordingSource rec(std::make_unique<PathSource>(twoKeys(), PathSource::Interpolation::Smooth, false), log);
    for (int i = 0; i < 40; ++i) live.push_back(rec.poll(0.1 * i));
  }
  auto replay = ReplaySource::load(log);
  ASSERT_EQ(replay->records().size(), 40u);
  for (int i = 0; i < 40; ++i) {
    const TrackingSample s = replay->poll(0.1 * i + 0.01);  // between records: the one before
    ASSERT_TRUE(s.head);
    EXPECT_TRUE(s.head->position.isApprox(live[static_cast<std::size_t>(i)].head->position, 1e-6f));
    EXPECT_TRUE(s.head->orientation.isApprox(live[static_cast<std::size_t>(i)].head->orientation, 1e-6f));
    EXPECT_NEAR(s.headTime, live[static_cast<std::size_t>(i)].headTime, 1e-9);
  }
  EXPECT_FALSE(replay->poll(-1.0).head);  // before the first record
  // A damaged log names its line.
  const auto bad = test::writeFile(dir / "bad.csv", "# mpscave tracking log v1\nnot,the,columns\n");
  EXPECT_THROW(ReplaySource::load(bad), ConfigError);
}

TEST(Tracking, ASilentSourceIsHeldThenFallsBackWithOneWarning) {
  std::vector<std::string> warnings;
  HeadGuard guard(0.5, defaultHeadPose(), [&](const std::string& w) { warnings.push_back(w); });
  TrackingSample s;
  s.head = Pose{Eigen::Vector3f(0.3f, 1.7f, 0.2f), Eigen::Quaternionf::Identity()};
  s.headTime = 1.0;
  EXPECT_TRUE(guard.head(s, 1.0).position.isApprox(s.head->position));
  EXPECT_EQ(guard.state(), HeadGuard::State::Tracked);
  EXPECT_TRUE(guard.head(s, 1.4).position.isApprox(s.head->position));  // silent for 0.4 s: held
  EXPECT_EQ(guard.state(), HeadGuard::State::Held);
  EXPECT_TRUE(guard.head(s, 1.6).position.isApprox(defaultHeadPose().position));  // 0.6 s: fallback
  EXPECT_EQ(guard.state(), HeadGuard::State::Fallback);
  guard.head(s, 2.0);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("default head pose"), std::string::npos);
  s.headTime = 2.1;  // the source speaks again
  EXPECT_TRUE(guard.head(s, 2.1).position.isApprox(s.head->position));
  EXPECT_EQ(guard.state(), HeadGuard::State::Tracked);
  EXPECT_EQ(warnings.size(), 2u);  // "head pose back"
  // A source that never sent anything: the default pose.
  HeadGuard fresh(0.5, defaultHeadPose());
  EXPECT_TRUE(fresh.head(TrackingSample{}, 0.0).position.isApprox(defaultHeadPose().position));
}

TEST(Tracking, SpecificationsOpenTheirSources) {
  EXPECT_NE(openTracking("fixed").source->description().find("fixed"), std::string::npos);
  const auto fixed = openTracking("fixed:0.5,1.7,-0.2,90").source->poll(0);
  EXPECT_TRUE(fixed.head->position.isApprox(Eigen::Vector3f(0.5f, 1.7f, -0.2f)));
  EXPECT_THROW(openTracking("fixed:1,2"), ConfigError);
  EXPECT_THROW(openTracking("dtrack:70000"), ConfigError);
  EXPECT_THROW(openTracking("walk.txt"), ConfigError);
  const auto dir = test::scratch("specs");
  const auto cfg = test::writeFile(dir / "tracker.json", R"({"version": 1, "type": "dtrack", "port": 0, "hold_seconds": 2.0,
      "fallback": {"position": [0, 1.7, 0.5]}})");
  const TrackingSetup setup = openTracking(cfg);
  EXPECT_DOUBLE_EQ(setup.holdSeconds, 2.0);
  EXPECT_TRUE(setup.fallback.position.isApprox(Eigen::Vector3f(0, 1.7f, 0.5f)));
  EXPECT_NE(setup.source->description().find("DTrack on UDP 127.0.0.1:"), std::string::npos);
  const auto typo = test::writeFile(dir / "typo.json", R"({"version": 1, "type": "dtrack", "prot": 5000})");
  try {
    openTracking(typo);
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("/prot: unknown key"), std::string::npos) << e.what();
  }
}

TEST(Navigation, TrackerSpaceIsPlacedTurnedAndFlown) {
  // z-up world: the viewer at (2, 3, 0) facing +x; tracker -z (ahead) must map to world +x.
  Navigation nav = Navigation::lookingAt({2, 3, 0}, {10, 3, 5}, WorldUp::Z);
  EXPECT_TRUE(nav.toWorld(Eigen::Vector3f(0, 0, -1)).isApprox(Eigen::Vector3f(3, 3, 0), 1e-5f));
  EXPECT_TRUE(nav.toWorld(Eigen::Vector3f(0, 1.6f, 0)).isApprox(Eigen::Vector3f(2, 3, 1.6f), 1e-5f));
  EXPECT_TRUE((nav.trackerFromWorld() * nav.worldFromTracker()).isIdentity(1e-5f));
  // Full forward on the joystick for 1 s with the wand pointing ahead: 1.5 m along world +x.
  WandState wand;
  wand.joystick = {0.0f, 1.0f};
  nav.fly(wand, Eigen::Vector3f(0, 1.6f, 0), 1.0, NavigationSettings{});
  EXPECT_TRUE(nav.position().isApprox(Eigen::Vector3f(3.5f, 3, 0), 1e-5f));
  // Turning keeps the head where it is in the world.
  const Eigen::Vector3f head(0.4f, 1.6f, 0.3f);
  const Eigen::Vector3f before = nav.toWorld(head);
  wand.joystick = {-1.0f, 0.0f};  // left: turn left
  nav.fly(wand, head, 2.0, NavigationSettings{});
  EXPECT_NEAR(nav.heading(), 0.0f, 1e-4f);  // from -90 degrees (facing +x), 90 degrees to the left
  EXPECT_TRUE(nav.toWorld(head).isApprox(before, 1e-5f) || (nav.toWorld(head) - before).norm() < 1e-4f);
  // y-up world (2D slabs): heading 0 looks along -z.
  const Navigation slab({0.2f, 0, 1.5f}, 0.0f, WorldUp::Y);
  EXPECT_TRUE(slab.toWorld(Eigen::Vector3f(0, 0, -1)).isApprox(Eigen::Vector3f(0.2f, 0, 0.5f), 1e-5f));
}

}  // namespace
}  // namespace mpscave::vr
