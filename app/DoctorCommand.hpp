#pragma once
// `mpscave doctor`: what this machine can run, in plain words (README, Exit codes), and `mpscave --version`.

#include <string>

namespace mpscave::app {

/// The version line: version, commit, build type, and what was built in (EGL, OpenXR, MPI).
std::string versionText();

/// Checks the off-screen renderer (EGL: a GPU's driver or Mesa's llvmpipe), the X display (windows), the
/// OpenXR runtime and the DTrack port, and prints what works and what does not. Returns 0 when off-screen
/// rendering works, 3 when it does not (no usable graphics).
int runDoctorCommand();

}  // namespace mpscave::app
