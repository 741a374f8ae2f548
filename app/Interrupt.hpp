#pragma once
// SIGINT (Ctrl-C) and SIGTERM end a long command (run, play, render --frames, simulate, bake, tracking) as
// Escape ends a window: the loop stops at its next frame or step, threads are stopped and joined, outputs
// are closed whole and the report and summary are written; the command then exits with 128 + the signal
// (130 for SIGINT, 143 for SIGTERM). A second signal ends the process at once (the default action).

namespace mpscave::app {

/// Installs the handlers; once, at the start of main.
void catchInterrupts();
/// The signal that asked the command to end, or 0.
int interruptSignal();
inline bool interrupted() {
  return interruptSignal() != 0;
}
/// "SIGINT" or "SIGTERM" (or "signal").
const char* interruptName();
/// 128 + the signal.
int interruptedExitCode();

}  // namespace mpscave::app
