// Display files: the shipped ones load, .pvx and JSON of the same CAVE give identical views, and bad
// configurations are reported naming the file and the wall.

#include <gtest/gtest.h>

#include "VrTestSupport.hpp"
#include "mpscave/vr/Display.hpp"
#include "mpscave/vr/Errors.hpp"

namespace mpscave::vr {
namespace {

std::string errorOf(const std::string& path) {
  try {
    loadDisplay(path);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Display, ShippedConfigurationsLoad) {
  for (const char* name : {"cave4.json", "cave5.json", "powerwall.json", "cave_lab.json", "hmd.json", "desktop.json",
                           "cave4.pvx"}) {
    SCOPED_TRACE(name);
    const Display d = loadDisplay(test::asset(name));
    EXPECT_FALSE(d.screens.empty());
    const DisplayViews v = displayViews(d, defaultHeadPose());
    EXPECT_TRUE(v.skipped.empty());
    EXPECT_FALSE(v.views.empty());
  }
  EXPECT_EQ(loadDisplay(test::asset("cave4.json")).screens.size(), 4u);
  EXPECT_EQ(loadDisplay(test::asset("cave5.json")).screens.size(), 5u);
  const Display hmd = loadDisplay(test::asset("hmd.json"));
  ASSERT_TRUE(hmd.hmd);
  EXPECT_FLOAT_EQ(hmd.eyeSeparation, 0.063f);
  EXPECT_EQ(hmd.screens[0].width, 1832);
  const Display desk = loadDisplay(test::asset("desktop.json"));
  ASSERT_EQ(desk.screens.size(), 1u);
  EXPECT_EQ(desk.screens[0].name, "front");
  EXPECT_EQ(desk.screens[0].stereo, StereoMode::Anaglyph);
  EXPECT_EQ(desk.windowSize, std::make_pair(1024, 1024));
}

TEST(Display, PvxAndJsonOfTheSameCaveGiveIdenticalViews) {
  const Display json = loadDisplay(test::asset("cave4.json"));
  const Display pvx = loadDisplay(test::asset("cave4.pvx"));
  ASSERT_EQ(json.screens.size(), pvx.screens.size());
  EXPECT_FLOAT_EQ(json.eyeSeparation, pvx.eyeSeparation);
  for (std::size_t i = 0; i < json.screens.size(); ++i) {
    EXPECT_EQ(json.screens[i].name, pvx.screens[i].name);
    EXPECT_EQ(json.screens[i].width, pvx.screens[i].width);
    EXPECT_EQ(json.screens[i].height, pvx.screens[i].height);
    ASSERT_TRUE(pvx.screens[i].window);
    EXPECT_EQ(json.screens[i].window->x, pvx.screens[i].window->x);
  }
  for (const Eigen::Vector3f& p : {Eigen::Vector3f(0, 1.6f, 0), Eigen::Vector3f(0.7f, 1.2f, -0.9f), Eigen::Vector3f(-1.1f, 1.9f, 1.2f)}) {
    Pose head;
    head.position = p;
    head.orientation = yawPitchRoll(25, 10, -5);
    const DisplayViews a = displayViews(json, head), b = displayViews(pvx, head);
    ASSERT_EQ(a.views.size(), b.views.size());
    for (std::size_t i = 0; i < a.views.size(); ++i) {
      const render::View va = renderView(a.views[i].view, Eigen::Matrix4f::Identity(), 0.05f, 500.0f);
      const render::View vb = renderView(b.views[i].view, Eigen::Matrix4f::Identity(), 0.05f, 500.0f);
      EXPECT_TRUE(va.view.isApprox(vb.view, 1e-6f));
      EXPECT_TRUE(va.projection.isApprox(vb.projection, 1e-6f));
    }
  }
}

const char* kCaveHead = R"({"version": 1, "type": "cave", "walls": [)";

TEST(Display, CornersThatAreNotARectangleNameTheFileAndTheWall) {
  const auto dir = test::scratch("display_errors");
  const std::string skew = test::writeFile(dir / "skew.json", std::string(kCaveHead) +
      R"({"name": "front", "lower_left": [-1.5, 0, -1.5], "lower_right": [1.5, 0, -1.5],
          "upper_left": [-1.2, 3, -1.5], "pixels": [100, 100]}]})");
  const std::string e1 = errorOf(skew);
  EXPECT_NE(e1.find("skew.json"), std::string::npos) << e1;
  EXPECT_NE(e1.find("wall \"front\""), std::string::npos) << e1;
  EXPECT_NE(e1.find("not 90"), std::string::npos) << e1;

  const std::string flat = test::writeFile(dir / "flat.json", std::string(kCaveHead) +
      R"({"name": "a", "pixels": [10, 10], "lower_left": [0, 0, -1], "lower_right": [1, 0, -1], "upper_left": [1, 0, -1]},
         {"name": "b", "pixels": [10, 10], "lower_left": [0, 0, -1], "lower_right": [0, 0, -1], "upper_left": [0, 1, -1]}]})");
  const std::string e2 = errorOf(flat);
  EXPECT_NE(e2.find("wall \"a\""), std::string::npos) << e2;
  EXPECT_NE(e2.find("zero area"), std::string::npos) << e2;
}

TEST(Display, ZeroOrNegativeSizesAndUnknownStereoModesAreRejected) {
  const auto dir = test::scratch("display_sizes");
  const std::string wall = R"("lower_left": [-1, 0, -1], "lower_right": [1, 0, -1], "upper_left": [-1, 2, -1])";
  const std::string zero = test::writeFile(dir / "zero.json", std::string(kCaveHead) + R"({"name": "front", "pixels": [0, 768], )" + wall + "}]}");
  const std::string e1 = errorOf(zero);
  EXPECT_NE(e1.find("wall \"front\""), std::string::npos) << e1;
  EXPECT_NE(e1.find("0x768"), std::string::npos) << e1;
  const std::string negative = test::writeFile(dir / "negative.json", std::string(kCaveHead) + R"({"name": "side", "pixels": [1024, -5], )" + wall + "}]}");
  EXPECT_NE(errorOf(negative).find("wall \"side\""), std::string::npos) << errorOf(negative);
  const std::string mode = test::writeFile(dir / "mode.json", std::string(kCaveHead) + R"({"name": "front", "pixels": [64, 64], "stereo": "interlaced", )" + wall + "}]}");
  const std::string e3 = errorOf(mode);
  EXPECT_NE(e3.find("/walls/0/stereo"), std::string::npos) << e3;
  EXPECT_NE(e3.find("unknown word \"interlaced\""), std::string::npos) << e3;
  EXPECT_NE(e3.find("anaglyph"), std::string::npos) << e3;  // the choices are listed
  const std::string key = test::writeFile(dir / "key.json", std::string(kCaveHead) + R"({"name": "front", "pixels": [64, 64], "colour": 1, )" + wall + "}]}");
  EXPECT_NE(errorOf(key).find("/walls/0/colour: unknown key"), std::string::npos) << errorOf(key);
  const std::string hmd = test::writeFile(dir / "hmd.json", R"({"version": 1, "type": "hmd", "hmd": {"ipd": 0.063, "pixels": [100, 100],
      "left_eye": {"fov_deg": {"left": 40, "right": -40, "up": 40, "down": -40}},
      "right_eye": {"fov_deg": {"left": -40, "right": 40, "up": 40, "down": -40}}}})");
  EXPECT_NE(errorOf(hmd).find("left must be less than right"), std::string::npos) << errorOf(hmd);
  EXPECT_NE(errorOf((dir / "missing.json").string()).find("cannot open"), std::string::npos);
  // A number beyond double's range: a JSON error naming the file (it escaped as nlohmann's out_of_range).
  const std::string huge = test::writeFile(
      dir / "huge.json",
      std::string(kCaveHead) +
          R"({"name": "front", "pixels": [64, 64], "lower_left": [-1e999, 0, -1], "lower_right": [1, 0, -1], "upper_left": [-1, 2, -1]}]})");
  EXPECT_NE(errorOf(huge).find("huge.json: not valid JSON"), std::string::npos) << errorOf(huge);
}

TEST(Display, BadPvxFilesNameTheMachineAndTheLine) {
  const auto dir = test::scratch("display_pvx");
  const std::string skew = test::writeFile(dir / "skew.pvx", R"(<?xml version="1.0" ?>
<pvx>
  <Process Type="server">
    <Machine Name="front" LowerLeft="-1 -1 -1" LowerRight="1 -1 -1" UpperRight="1.3 1 -1"/>
  </Process>
</pvx>)");
  const std::string e1 = errorOf(skew);
  EXPECT_NE(e1.find("Machine \"front\" (line 4)"), std::string::npos) << e1;
  EXPECT_NE(e1.find("not 90"), std::string::npos) << e1;
  const std::string broken = test::writeFile(dir / "broken.pvx", "<pvx>\n<Process>\n<Machine Name=\"x\" LowerLeft=\"0 0 0\"\n</pvx>");
  EXPECT_NE(errorOf(broken).find("malformed XML"), std::string::npos) << errorOf(broken);
  const std::string numbers = test::writeFile(dir / "numbers.pvx", R"(<pvx><Process>
<Machine Name="w" LowerLeft="0 0" LowerRight="1 0 0" UpperRight="1 1 0"/></Process></pvx>)");
  EXPECT_NE(errorOf(numbers).find("LowerLeft=\"0 0\": expected three numbers"), std::string::npos) << errorOf(numbers);
}

}  // namespace
}  // namespace mpscave::vr
