#pragma once
// The scene description: everything a simulation run needs, loaded and validated from a versioned
// JSON file (see docs/scene-format.md, generated from the one parameter table in SceneSchema.cpp).

#include <Eigen/Core>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace mpscave::sim {

enum class PressureSource { Derived, Density, Divergence, Mixed };  ///< docs/method.md eq. 37, 34, div, mixed
enum class DensityEstimate { NumberDensity, Deformation };          ///< Rho* from n*/n0 or from eq. 22
enum class SolverKind { DeflatedCg, Iccg, Cholmod };
enum class TimeStepMode { Fixed, Adaptive };
enum class NegativePressure { Clamp, Keep };
/// Wall particles' pressure: an unknown of the system (Koshizuka & Oka) or, seen from each fluid
/// neighbour, its own pressure plus the hydrostatic difference, not below zero (a Neumann wall, dP/dn =
/// rho0 g.n; walls and dummies alike).
enum class WallPressure { Solved, Mirrored };
/// How solids act on the water: wall and dummy particles (pressure per WallPressure), or signed distance
/// fields whose wall terms come from a volume map (sim/src/DistanceWalls.hpp; no solid particles).
enum class WallModel { Particles, Distance };
/// The distance walls' viscous condition: the water's velocity at the wall is zero, or only its normal
/// part is.
enum class WallSlip { NoSlip, FreeSlip };
enum class GradientScheme {
  Corrected,
  Standard
};  ///< minimum-pressure gradient with / without corrective matrix

/// Box sides by name. In 2D: left/right = x, bottom/top = y. In 3D: left/right = x, front/back = y,
/// bottom/top = z (z is up).
enum class Side { Left, Right, Bottom, Top, Front, Back };

/// The axis a side lies across (0 = x; dim - 1 = up, for bottom and top; 1 in 3D, for front and back).
inline int sideAxis(Side s, int dim) {
  return (s == Side::Left || s == Side::Right) ? 0 : (s == Side::Bottom || s == Side::Top) ? dim - 1 : 1;
}
/// Whether the side is the upper end of its axis (right, top, back).
inline bool sideIsUpper(Side s) {
  return s == Side::Right || s == Side::Top || s == Side::Back;
}

/// Axis-aligned box in metres; in 2D the third component is unused (0).
struct Box {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
};

struct FluidBox {
  Box box;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< initial velocity, m/s
};

/// A tank: solid walls around `inner`, none on the open sides.
struct Tank {
  Box inner;
  std::vector<Side> open;
  int wallLayers = 2;   ///< particles whose pressure is solved
  int dummyLayers = 2;  ///< particles that only complete the number density
  /// Layers of solid particles in all: the walls' thickness in l0.
  int solidLayers() const { return wallLayers + dummyLayers; }
  /// Whether there is no wall at the lower (upper = false) or upper end of `axis`.
  bool isOpen(int axis, bool upper, int dim) const {
    for (Side s : open)
      if (sideAxis(s, dim) == axis && sideIsUpper(s) == upper) return true;
    return false;
  }
};

/// Water entering the scene: particles emitted in layers at the upstream face of `zone` and driven at
/// `velocity` (along one axis, normal to that face) while inside it, so the flow rate is exactly the
/// face's area times the speed. Instead of simulating the reservoir the water comes from.
struct Inflow {
  Box zone;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();    ///< m/s, along one axis
  double start = 0.0;                                    ///< s
  double end = std::numeric_limits<double>::infinity();  ///< s
};

/// A solid from a mesh file (3D): its signed distance, sampled on the particle lattice, gives wall particles
/// within l0/4 of its surface and inside it, dummy particles deeper (app/ builds the distance through
/// the render layer's mesh level set; the simulation only samples it).
struct SolidMesh {
  std::string name;
  std::string file;  ///< resolved against the scene file's folder
  double scale = 1.0;
  bool fileUpY = false;  ///< the file's up axis is y (glTF, most OBJ exporters); the scene's is z
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  ///< m, after scaling and rotation
  Eigen::Vector3d colour{0.7, 0.7, 0.7};                  ///< linear albedo, for display
  int wallLayers = 2;
  int dummyLayers = 1;
};

/// How the render layer builds the water surface (the simulator does not read it). Lengths in l0 or metres;
/// unset lengths take the method's measured defaults (render::SurfaceSettings::forMethod).
struct WaterSurface {
  std::string method = "smooth";  ///< "smooth" or "spheres"
  std::string rasteriser = "blocks";
  bool lengthsInL0 = true;
  std::optional<double> voxelSize, particleRadius, searchRadius;
  int smoothingPasses = 1;
  double adaptivity = 0.0;
  double slabThickness = 0.1;  ///< m
};

/// The viewer's start (tracker origin and facing) for CAVE and HMD views; read by app/ and vr/.
/// A kinematic solid (distance walls only): a shape about its centre, moved along a prescribed path. The
/// water feels it through the distance walls' terms at its velocity (a moving wall pushes the water, no-slip
/// drags it), and the force it takes from the water is reported.
enum class BodyShape { Box, Sphere, Capsule };
struct BodyKeyframe {
  double time = 0.0;                                   ///< s
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  ///< of the centre, m
};
struct Body {
  std::string name;
  BodyShape shape = BodyShape::Box;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  ///< box: full edge lengths, m
  double radius = 0.0;                             ///< sphere and capsule, m
  double length = 0.0;  ///< capsule: between its end caps' centres, along the up axis (y in 2D, z in 3D), m
  /// The centre's keyframes (times strictly increasing), linear between them and held before the first
  /// and after the last; one keyframe with `velocity` is a constant motion.
  std::vector<BodyKeyframe> path;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  ///< m/s, with a one-keyframe path
  /// Floating: moved by the water's force and gravity from its start (the one keyframe) at its initial
  /// velocity, kg/m^3; 0 for a kinematic body. Translation only (it does not turn).
  double density = 0.0;
  bool floating() const { return density > 0.0; }
  /// Its volume in `dim` dimensions (m^3; m^2 in 2D: per metre of depth).
  double volume(int dim) const;
  Eigen::Vector3d centreAt(double t) const;
  Eigen::Vector3d velocityAt(double t) const;
  /// Signed distance (m, negative inside) at `local`, a point relative to the centre, in `dim` dimensions.
  double distance(const Eigen::Vector3d& local, int dim) const;
  /// Half the extent of the shape about its centre, per axis, m.
  Eigen::Vector3d halfExtent(int dim) const;
};

struct Viewer {
  std::optional<Eigen::Vector3d> position;  ///< m
  std::optional<Eigen::Vector3d> lookAt;    ///< m
};

struct Scene {
  std::string file;  ///< where it was loaded from (for messages)
  int version = 1;
  std::string description;
  int dimension = 2;
  double l0 = 0.0;                                    ///< particle spacing, m
  double rho0 = 1000.0;                               ///< rest density, kg/m^3
  double nu = 1e-6;                                   ///< kinematic viscosity, m^2/s
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();  ///< m/s^2

  // Time stepping
  double endTime = 0.0;         ///< s
  double outputInterval = 0.0;  ///< s
  TimeStepMode stepMode = TimeStepMode::Adaptive;
  double fixedDt = 1e-3;       ///< s, for TimeStepMode::Fixed
  double courant = 0.2;        ///< dt <= courant * l0 / max speed
  double maxDt = 1e-3;         ///< s, upper bound of the adaptive step
  double viscousNumber = 0.2;  ///< dt <= viscousNumber * l0^2 / nu

  // Pressure (process 2)
  PressureSource source = PressureSource::Derived;
  DensityEstimate densityEstimate = DensityEstimate::NumberDensity;
  SolverKind solver = SolverKind::DeflatedCg;
  double tolerance = 1e-6;  ///< relative residual of the pressure solve
  int maxIterations = 2000;
  double relaxation = 0.3;       ///< weight of the density deviation in the derived and density sources
  double gamma = 0.01;           ///< relaxation of the density term in the mixed source
  double compressibility = 0.0;  ///< alpha, 1/Pa (Ikeda et al. 2001)
  NegativePressure negativePressure = NegativePressure::Clamp;
  GradientScheme gradient = GradientScheme::Corrected;
  WallPressure wallPressure = WallPressure::Solved;
  WallModel walls = WallModel::Particles;
  WallSlip wallSlip = WallSlip::NoSlip;

  // Operators and boundary conditions, lengths in units of l0
  double reGradient = 2.1;
  double reLaplacian = 3.1;
  double surfaceBeta = 0.97;
  double surfaceSeedBeta = 0.9;  ///< below it a candidate is surface at once; above, only joined to one
  double surfaceCentroidOffset = 0.2;
  double collisionDistance = 0.5;
  double restitution = 0.2;
  int collisionPasses = 2;

  // Geometry
  std::optional<Tank> tank;
  std::vector<FluidBox> fluid;
  std::vector<Box> obstacles;
  std::vector<Inflow> inflows;
  std::vector<Box> outflows;  ///< fluid particles entering one are removed
  std::vector<SolidMesh> meshes;
  std::vector<Body> bodies;  ///< kinematic solids (distance walls)
  Box domain;  ///< particles leaving it stop the run (default: around the tank and obstacles)

  WaterSurface waterSurface;
  Viewer viewer;
};

/// Reads and validates a scene file. Throws InputError naming the file, the JSON pointer and what was
/// expected (unknown key, wrong type, out-of-range value, fluid outside the tank or overlapping a wall).
Scene loadScene(const std::string& path);

/// Same, from JSON text; `file` names the source in messages.
Scene parseScene(const std::string& jsonText, const std::string& file);

/// The scene parameter table as Markdown (the documentation is generated from the table the parser uses).
std::string sceneParameterTable();

const char* toString(PressureSource);
const char* toString(DensityEstimate);
const char* toString(SolverKind);
/// Every solver kind, and their scene words ("deflated-cg", "iccg", "cholmod") in that order.
constexpr SolverKind kSolverKinds[] = {SolverKind::DeflatedCg, SolverKind::Iccg, SolverKind::Cholmod};
std::vector<std::string> solverWords();
/// The solver a scene word names; std::invalid_argument for others.
SolverKind solverKindFromWord(const std::string& word);

}  // namespace mpscave::sim
