#pragma once
// Error types of the simulation layer. Libraries throw; only app/main.cpp turns these into exit codes.

#include <cstdint>
#include <stdexcept>
#include <string>

namespace mpscave::sim {

/// Bad user input (a scene file): names the file, the JSON pointer and what was expected.
/// The binary reports it with exit code 2 and writes nothing.
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, std::string pointer, const std::string& what)
      : std::runtime_error(format(file, pointer, what)),
        file_(std::move(file)),
        pointer_(std::move(pointer)) {}
  const std::string& file() const { return file_; }
  const std::string& pointer() const { return pointer_; }

 private:
  static std::string format(const std::string& file, const std::string& pointer, const std::string& what) {
    return file + (pointer.empty() ? std::string() : ": at " + pointer) + ": " + what;
  }
  std::string file_;
  std::string pointer_;
};

/// The simulation detected its own failure (NaN/Inf, a particle leaving the domain, a solver that did
/// not converge). Names the step, the particle (its id, i.e. its index in the initial state) and the
/// quantity. The state that produced it is never written as output.
class SimulationFailure : public std::runtime_error {
 public:
  static constexpr std::int64_t kNoParticle = -1;
  SimulationFailure(std::int64_t step, double time, std::int64_t particle, std::string quantity,
                    const std::string& detail)
      : std::runtime_error(format(step, time, particle, quantity, detail)),
        step_(step),
        particle_(particle),
        quantity_(std::move(quantity)) {}
  std::int64_t step() const { return step_; }
  std::int64_t particle() const { return particle_; }
  const std::string& quantity() const { return quantity_; }

 private:
  static std::string format(std::int64_t step, double time, std::int64_t particle,
                            const std::string& quantity, const std::string& detail) {
    std::string s =
        "simulation failed at step " + std::to_string(step) + " (t = " + std::to_string(time) + " s)";
    if (particle != kNoParticle) s += ", particle " + std::to_string(particle);
    return s + ", " + quantity + ": " + detail;
  }
  std::int64_t step_;
  std::int64_t particle_;
  std::string quantity_;
};

}  // namespace mpscave::sim
