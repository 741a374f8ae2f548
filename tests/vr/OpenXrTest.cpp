// `mpscave run/play --display openxr.json` against the test runtime (tests/vr/openxr/TestRuntime.cpp, found
// by the Khronos loader through XR_RUNTIME_JSON): the session reaches the focused state, every frame
// submits one projection layer with both eyes at the located poses, the eye images match what the
// off-screen HMD display draws for the same pose and field of view; session loss gives a new session,
// the user quitting from the runtime ends the run cleanly; no runtime gives a clear message and exit 3.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "RunBinary.hpp"
#include "mpscave/render/Image.hpp"

namespace fs = std::filesystem;
using mpscave::render::Image;

namespace {

using mpscave::test::Result;
using mpscave::test::run;

std::string text(const fs::path& p) {
  std::stringstream s;
  s << std::ifstream(p).rdbuf();
  return s.str();
}

std::vector<nlohmann::json> lines(const fs::path& p) {
  std::vector<nlohmann::json> out;
  std::ifstream in(p);
  std::string line;
  while (std::getline(in, line))
    if (!line.empty()) out.push_back(nlohmann::json::parse(line));
  return out;
}

/// A raw RGBA dump of the test runtime (bottom row first) as an image (top row first).
Image readRaw(const fs::path& p, int width, int height) {
  Image image;
  image.width = width;
  image.height = height;
  image.rgba.resize(static_cast<std::size_t>(width) * height * 4);
  std::ifstream in(p, std::ios::binary);
  const std::size_t stride = static_cast<std::size_t>(width) * 4;
  for (int y = height - 1; y >= 0; --y) in.read(reinterpret_cast<char*>(image.rgba.data() + y * stride), stride);
  EXPECT_TRUE(in) << p << " is shorter than " << width << " x " << height;
  return image;
}

double luminanceSpread(const Image& image) {
  double sum = 0.0, sum2 = 0.0;
  const std::size_t n = static_cast<std::size_t>(image.width) * image.height;
  for (std::size_t i = 0; i < n; ++i) {
    const double y = 0.3 * image.rgba[4 * i] + 0.6 * image.rgba[4 * i + 1] + 0.1 * image.rgba[4 * i + 2];
    sum += y;
    sum2 += y * y;
  }
  const double mean = sum / static_cast<double>(n);
  return std::sqrt(std::max(0.0, sum2 / static_cast<double>(n) - mean * mean));
}

class OpenXr : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("mpscave_openxr_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "xr");
    // A block of water at eye height 1 m in front of the viewer, baked to a one-frame cache: every frame
    // shows the same water, so the live HMD and the off-screen display can be compared.
    std::ofstream(dir_ / "scene.json") << R"({"format": "mpscave-scene", "version": 1, "dimension": 3, "l0": 0.04,
      "time": {"end": 0.01, "output_interval": 0.01}, "kernel": {"re_laplacian": 2.1},
      "tank": {"min": [-0.4, -0.4, 0], "max": [0.4, 0.4, 1.6], "wall_layers": 2, "dummy_layers": 1},
      "fluid": [{"min": [-0.2, -0.2, 0], "max": [0.2, 0.2, 1.4]}],
      "viewer": {"position": [0, -1.2, 0], "look_at": [0, 0, 1.0]}})";
    const Result bake = run("bake " + (dir_ / "scene.json").string() + " --out " + cache() + " --until 0");
    ASSERT_EQ(bake.code, 0) << bake.output;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string cache() const { return (dir_ / "water.mpscache").string(); }
  std::string runtime(const std::string& script = "") const {
    return "XR_RUNTIME_JSON=" + std::string(MPSCAVE_TEST_XR_RUNTIME) + " MPSCAVE_TEST_XR_OUT=" + (dir_ / "xr").string() +
           " MPSCAVE_TEST_XR_SCRIPT=" + (script.empty() ? std::string("none") : script);
  }
  std::string openxr() const { return std::string(MPSCAVE_ASSETS) + "/displays/openxr.json"; }
  fs::path dir_;
};

}  // namespace

TEST_F(OpenXr, FocusedSessionSubmitsBothEyesAsTheOffscreenHmdDrawsThem) {
  const Result live = run("play " + cache() + " --display " + openxr() + " --frames 5 --out " + (dir_ / "live").string(),
                          runtime());
  ASSERT_EQ(live.code, 0) << live.output;
  const std::string events = text(dir_ / "xr" / "events.log");
  for (const char* expected :
       {"extension XR_KHR_opengl_enable", "extension XR_MNDX_egl_enable", "egl shared context, OpenGL",
        "session 1 egl", "space stage", "swapchain 320x336 srgb", "begin session", "state focused",
        "suggested /interaction_profiles/khr/simple_controller",
        "suggested /interaction_profiles/oculus/touch_controller", "request exit", "end session",
        "state exiting", "destroy session", "destroy instance"})
    EXPECT_NE(events.find(expected), std::string::npos) << expected << " missing from\n" << events;
  const auto frames = lines(dir_ / "xr" / "frames.jsonl");
  ASSERT_GE(frames.size(), 5u);
  for (const auto& f : frames) {
    ASSERT_EQ(f["layers"].size(), 1u) << f.dump();
    const auto& layer = f["layers"][0];
    EXPECT_EQ(layer["type"], "projection");
    EXPECT_EQ(layer["space"], "stage");
    ASSERT_EQ(layer["views"].size(), 2u);
    for (int e = 0; e < 2; ++e) {
      const auto& v = layer["views"][e];
      // The pose the runtime located for that frame: head at 1.6 m, eyes 63 mm apart.
      EXPECT_NEAR(v["pose"][0].get<double>(), e == 0 ? -0.0315 : 0.0315, 1e-6);
      EXPECT_NEAR(v["pose"][1].get<double>(), 1.6, 1e-6);
      EXPECT_NEAR(v["pose"][6].get<double>(), 1.0, 1e-6);
      EXPECT_NEAR(v["fov"][0].get<double>(), (e == 0 ? -50.0 : -43.0) * M_PI / 180.0, 1e-5);
      EXPECT_EQ(v["rect"][2], 320);
      EXPECT_EQ(v["rect"][3], 336);
      EXPECT_GE(v["released"].get<int>(), 0);
    }
  }
  // The same water, pose and fields of view through the off-screen HMD display.
  const Result off = run("play " + cache() + " --display " + std::string(MPSCAVE_VR_TEST_DATA) +
                         "/xr_test_hmd.json --tracking fixed:0,1.6,0 --frames 1 --out " + (dir_ / "off").string());
  ASSERT_EQ(off.code, 0) << off.output;
  for (const char* eye : {"left", "right"}) {
    const Image submitted = readRaw(dir_ / "xr" / ("frame_00003_" + std::string(eye) + ".rgba"), 320, 336);
    const Image expected = mpscave::render::readPng((dir_ / "off" / ("hmd_" + std::string(eye) + "_00000.png")).string());
    EXPECT_GT(luminanceSpread(submitted), 15.0) << eye << " eye image is blank";
    const auto c = mpscave::render::compareImages(submitted, expected, 6);
    ASSERT_TRUE(c.sameSize) << eye;
    EXPECT_LE(c.differingFraction, 0.005) << eye << ": " << c.differing << " pixels differ, largest " << c.maxDifference;
  }
  const auto summary = nlohmann::json::parse(text(dir_ / "live" / "summary.json"));
  EXPECT_EQ(summary["runtime"], "mpscave test runtime");
  EXPECT_EQ(summary["space"], "stage");
  EXPECT_EQ(summary["frames"].size(), 5u);
  EXPECT_EQ(summary["frames"][4]["state"], "focused");
}

TEST_F(OpenXr, SessionLossStartsANewSessionAndQuittingEndsCleanly) {
  // Lost after frame 2: a new session continues; the user quits from the runtime after frame 6.
  const Result r = run("play " + cache() + " --display " + openxr() + " --frames 1000 --out " + (dir_ / "live").string(),
                       runtime("loss_at=2,exit_at=6"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("session lost; starting a new one"), std::string::npos) << r.output;
  const std::string events = text(dir_ / "xr" / "events.log");
  EXPECT_NE(events.find("state loss_pending"), std::string::npos) << events;
  EXPECT_NE(events.find("session 2 egl"), std::string::npos) << events;
  EXPECT_NE(events.find("state exiting"), std::string::npos) << events;
  EXPECT_NE(events.find("destroy instance"), std::string::npos) << events;
  const auto frames = lines(dir_ / "xr" / "frames.jsonl");
  ASSERT_GE(frames.size(), 7u);
  EXPECT_EQ(frames[2]["session"], 1);
  EXPECT_EQ(frames[3]["session"], 2);
  EXPECT_EQ(frames.back()["frame"], 6) << "no frame after the user quit";
  const auto summary = nlohmann::json::parse(text(dir_ / "live" / "summary.json"));
  EXPECT_EQ(summary["sessions"], 2);
}

TEST_F(OpenXr, LocalSpaceWhereTheRuntimeHasNoStage) {
  const Result r = run("play " + cache() + " --display " + openxr() + " --frames 2 --out " + (dir_ / "live").string(),
                       runtime("no_stage"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(text(dir_ / "xr" / "events.log").find("space local"), std::string::npos);
  EXPECT_EQ(lines(dir_ / "xr" / "frames.jsonl").front()["layers"][0]["space"], "local");
}

TEST_F(OpenXr, NoRuntimeOrARefusingOneExitsWith3AndSaysWhatToDo) {
  Result r = run("play " + cache() + " --display " + openxr() + " --frames 2",
                 "XR_RUNTIME_JSON=" + (dir_ / "missing.json").string());
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("XR_ERROR"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("displays/hmd.json --offscreen"), std::string::npos) << r.output;
  r = run("play " + cache() + " --display " + openxr() + " --frames 2", runtime("fail_instance"));
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("xrCreateInstance failed: XR_ERROR_INITIALIZATION_FAILED"), std::string::npos) << r.output;
  // An OpenXR display is not for off-screen frames: the message names the HMD display instead.
  r = run("run " + (dir_ / "scene.json").string() + " --display " + openxr() + " --offscreen --out " + (dir_ / "y").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("an OpenXR display is live"), std::string::npos) << r.output;
}

TEST_F(OpenXr, ControllerButtonsRestartTheSceneAndPauseTheSimulation) {
  // The live pipeline (run): the restart button at frame 3 starts the scene again; pause at frame 6 holds it.
  std::string scene = text(dir_ / "scene.json");
  scene.replace(scene.find("\"end\": 0.01"), 11, "\"end\": 5.00");  // long enough not to end by itself
  std::ofstream(dir_ / "long.json") << scene;
  const Result r = run("run " + (dir_ / "long.json").string() + " --display " + openxr() + " --frames 12 --out " +
                           (dir_ / "live").string(),
                       runtime("restart_at=3,pause_at=6"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("scene restarted"), std::string::npos) << r.output;
  const auto summary = nlohmann::json::parse(text(dir_ / "live" / "summary.json"));
  EXPECT_EQ(summary["pipeline"]["restarts"], 1);
  EXPECT_EQ(summary["pipeline"]["mode"], "live");
  EXPECT_EQ(summary["frames"].size(), 12u);
  EXPECT_NE(text(dir_ / "xr" / "events.log").find("attached 1"), std::string::npos);
}

TEST_F(OpenXr, ARuntimeWithoutTheEglBindingGetsAGlxContextOnTheXDisplay) {
  // Like SteamVR: no XR_MNDX_egl_enable. Under Xvfb the renderer draws with GLX and the images still match.
  const Result r = run("play " + cache() + " --display " + openxr() + " --frames 3 --out " + (dir_ / "live").string(),
                       "xvfb-run -a -s '-screen 0 640x480x24' env " + runtime("no_egl"));
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string events = text(dir_ / "xr" / "events.log");
  EXPECT_NE(events.find("session 1 glx"), std::string::npos) << events;
  EXPECT_EQ(events.find("extension XR_MNDX_egl_enable"), std::string::npos) << events;
  EXPECT_NE(text(dir_ / "live" / "summary.json").find("GLX"), std::string::npos);
  const Result off = run("play " + cache() + " --display " + std::string(MPSCAVE_VR_TEST_DATA) +
                         "/xr_test_hmd.json --tracking fixed:0,1.6,0 --frames 1 --out " + (dir_ / "off").string());
  ASSERT_EQ(off.code, 0) << off.output;
  const Image submitted = readRaw(dir_ / "xr" / "frame_00002_left.rgba", 320, 336);
  const Image expected = mpscave::render::readPng((dir_ / "off" / "hmd_left_00000.png").string());
  EXPECT_GT(luminanceSpread(submitted), 15.0);
  const auto c = mpscave::render::compareImages(submitted, expected, 6);
  EXPECT_LE(c.differingFraction, 0.005) << c.differing << " pixels differ, largest " << c.maxDifference;
  // Without an X display the GLX binding is impossible: said so, exit 3.
  const Result none = run("play " + cache() + " --display " + openxr() + " --frames 3", "env -u DISPLAY " + runtime("no_egl"));
  EXPECT_EQ(none.code, 3) << none.output;
  EXPECT_NE(none.output.find("DISPLAY is unset"), std::string::npos) << none.output;
}

TEST_F(OpenXr, PlayAndRunPassTheKhronosCoreValidationLayer) {
  // Debian's openxr-layer-corevalidation (1.0.20), enabled as a user would. Its messages go to a file; an
  // error fails the test. The layer was built without XR_USE_PLATFORM_EGL, so it cannot parse the EGL
  // binding and refuses xrCreateSession with it (VUID-XrSessionCreateInfo-next-next, without calling the
  // runtime): the whole frame loop is validated through the GLX binding (under Xvfb), and the EGL path up
  // to xrCreateSession.
  const auto layer = [&](const std::string& name) {
    return "XR_ENABLE_API_LAYERS=XR_APILAYER_LUNARG_core_validation XR_CORE_VALIDATION_FILE_NAME=" +
           (dir_ / name).string() + " ";
  };
  const auto errors = [&](const std::string& name) {
    std::vector<std::string> found;
    std::ifstream in(dir_ / name);
    for (std::string line; std::getline(in, line);)
      if (line.find("VALID_ERROR") != std::string::npos) found.push_back(line);
    return found;
  };
  const std::string glx = "xvfb-run -a -s '-screen 0 640x480x24' env ";
  const Result play =
      run("play " + cache() + " --display " + openxr() + " --frames 5 --out " + (dir_ / "play").string(),
          glx + layer("play.txt") + runtime("no_egl"));
  ASSERT_EQ(play.code, 0) << play.output;
  EXPECT_NE(play.output.find("Core Validation output type"), std::string::npos) << "the layer did not load\n"
                                                                                << play.output;
  EXPECT_TRUE(errors("play.txt").empty()) << text(dir_ / "play.txt");
  EXPECT_NE(text(dir_ / "xr" / "events.log").find("session 1 glx"), std::string::npos);

  std::string scene = text(dir_ / "scene.json");
  scene.replace(scene.find("\"end\": 0.01"), 11, "\"end\": 5.00");
  std::ofstream(dir_ / "long.json") << scene;
  const Result live = run("run " + (dir_ / "long.json").string() + " --display " + openxr() +
                              " --frames 8 --out " + (dir_ / "run").string(),
                          glx + layer("run.txt") + runtime("restart_at=3,loss_at=5,no_egl"));
  ASSERT_EQ(live.code, 0) << live.output;
  EXPECT_NE(live.output.find("scene restarted"), std::string::npos) << live.output;
  EXPECT_TRUE(errors("run.txt").empty()) << text(dir_ / "run.txt");

  // The EGL binding: everything up to xrCreateSession is clean; the layer's refusal of the binding it
  // cannot parse is its only error, and mpscave reports it and exits 3 with nothing left behind.
  const Result egl =
      run("play " + cache() + " --display " + openxr() + " --frames 2", layer("egl.txt") + runtime());
  EXPECT_NE(egl.output.find("Core Validation output type"), std::string::npos) << egl.output;
  for (const auto& e : errors("egl.txt"))
    EXPECT_TRUE(e.find("VUID-XrSessionCreateInfo-next-next") != std::string::npos ||
                e.find("VUID-xrCreateSession-createInfo-parameter") != std::string::npos)
        << e << "\n"
        << text(dir_ / "egl.txt");
  if (egl.code != 0) {
    EXPECT_EQ(egl.code, 3) << egl.output;
    EXPECT_NE(egl.output.find("xrCreateSession(EGL) failed: XR_ERROR_VALIDATION_FAILURE"), std::string::npos)
        << egl.output;
  }
  EXPECT_EQ(egl.output.find("OpenXR-Loader"), std::string::npos) << "a handle outlived its instance\n"
                                                                 << egl.output;
}
