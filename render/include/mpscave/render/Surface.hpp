#pragma once
// Water surface reconstruction: fluid particles of a snapshot -> narrow-band level set -> triangle mesh.
// OpenVDB stays behind this header (render/surface/*.cpp); nothing here includes it.

#include <atomic>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>

#include "mpscave/render/TriangleMesh.hpp"
#include "mpscave/sim/Snapshot.hpp"

namespace mpscave::render {

/// How particles become a level set.
enum class SurfaceMethod {
  Spheres,  ///< union of particle spheres (distance to the nearest particle minus the radius)
  Smooth,   ///< Zhu & Bridson 2005: distance to the kernel-weighted mean of nearby particles minus the radius
};

/// Who rasterises. Blocks is the project's own leaf-block rasteriser (same fields as OpenVDB's, several
/// times faster, see README); OpenVdb runs openvdb::tools::ParticlesToLevelSet (spheres) or
/// openvdb::points::rasterizeSmoothSpheres (smooth), kept as the reference the tests compare against.
enum class Rasteriser { Blocks, OpenVdb };

/// Who meshes the blocks rasteriser's level set. Blocks is the project's own (uniform: the points and
/// triangles of volumeToMesh at adaptivity 0, several times faster, see README); OpenVdb runs
/// openvdb::tools::volumeToMesh on the grid, which also meshes at adaptivity > 0 (and always meshes the
/// openvdb rasteriser's grid).
enum class Mesher { Blocks, OpenVdb };

enum class LengthUnit { L0, Metre };

struct SurfaceSettings {
  SurfaceMethod method = SurfaceMethod::Smooth;
  Rasteriser rasteriser = Rasteriser::Blocks;
  Mesher mesher = Mesher::Blocks;          ///< with adaptivity > 0, volumeToMesh meshes whatever this says
  LengthUnit lengthUnit = LengthUnit::L0;  ///< unit of voxelSize, particleRadius and searchRadius
  double voxelSize = 1.0;
  double particleRadius = 0.6;
  double searchRadius = 2.0;   ///< smooth: the kernel's reach (>= particleRadius)
  int halfWidth = 3;           ///< narrow band half width, voxels
  int smoothingPasses = 1;     ///< Laplacian level-set filter passes after rasterising
  double adaptivity = 0.0;     ///< volumeToMesh adaptivity, 0 (uniform) to 1
  double slabThickness = 0.1;  ///< m; 2D snapshots are extruded to a slab |z| <= thickness / 2

  /// The measured defaults of a method (docs/water-surface.md): smooth is the default method.
  static SurfaceSettings forMethod(SurfaceMethod method);

  /// Lengths in metres for a snapshot of spacing l0.
  double metres(double length, double l0) const {
    return lengthUnit == LengthUnit::L0 ? length * l0 : length;
  }
  /// Throws std::invalid_argument naming the first setting out of range.
  void validate(double l0) const;
};

const char* toString(SurfaceMethod);
const char* toString(Rasteriser);
const char* toString(Mesher);

/// Milliseconds per stage of one reconstruction.
struct SurfaceTimes {
  double rasterise = 0.0;  ///< particles -> leaf blocks (the openvdb rasteriser: -> grid, band trimmed)
  double filter = 0.0;     ///< band trimmed and smoothed (volumeToMesh: then the grid from the blocks)
  double mesh = 0.0;       ///< triangles and normals
  double total() const { return rasterise + filter + mesh; }
};

/// The narrow-band level set (an openvdb::FloatGrid inside, assembled when first read), kept for export.
class LevelSet {
 public:
  struct Impl;
  explicit LevelSet(std::unique_ptr<Impl> impl);
  ~LevelSet();
  LevelSet(const LevelSet&) = delete;
  LevelSet& operator=(const LevelSet&) = delete;

  double voxelSize() const;  ///< m
  std::size_t activeVoxelCount() const;
  /// Signed distance at a world point (trilinear), m; the background (+- half width) far away.
  double valueAt(const Eigen::Vector3d& point) const;
  /// Writes a .vdb file (grid "surface", class level set) that Houdini and Blender open. Atomic.
  void writeVdb(const std::string& path) const;
  /// Reads the first float grid of a .vdb file. Throws std::runtime_error naming the file and the reason.
  static std::shared_ptr<const LevelSet> readVdb(const std::string& path);
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

/// The signed distance (m, negative inside) of a closed triangle mesh (OpenVDB meshToSignedDistanceField),
/// exact within `exteriorWidth` outside and `interiorWidth` inside the surface, +-width beyond. For solids
/// of a scene: the simulation samples it on its particle lattice.
std::shared_ptr<const LevelSet> meshLevelSet(const TriangleMesh& mesh, double voxelSize, double exteriorWidth,
                                             double interiorWidth);

struct Surface {
  TriangleMesh mesh;
  std::shared_ptr<const LevelSet> levelSet;
  SurfaceTimes times;
  std::size_t particles = 0;  ///< fluid particles used (2D: before extrusion)
  double time = 0.0;          ///< of the snapshot, s
  std::int64_t step = 0;
};

/// Bad particle data (a NaN or infinite position, or one too far out for the voxels): names the value.
class SurfaceInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Reconstructs the water surface of a snapshot's fluid particles (wall and dummy particles are not water).
/// Parallel inside (TBB). Reuses its buffers from call to call; one reconstruction at a time per object.
class SurfaceReconstructor {
 public:
  explicit SurfaceReconstructor(SurfaceSettings settings = {});
  ~SurfaceReconstructor();
  SurfaceReconstructor(SurfaceReconstructor&&) noexcept;
  SurfaceReconstructor& operator=(SurfaceReconstructor&&) noexcept;

  /// Returns nullopt when `cancel` became true during the work (checked between and inside the stages),
  /// e.g. because a newer snapshot arrived. An empty snapshot gives an empty mesh.
  /// Throws SurfaceInputError for non-finite fluid positions or ones beyond the voxels' reach (about 8.4
  /// million voxels from the origin along an axis), std::invalid_argument for bad settings.
  std::optional<Surface> reconstruct(const sim::Snapshot& snapshot,
                                     const std::atomic<bool>* cancel = nullptr);

  const SurfaceSettings& settings() const { return settings_; }

 private:
  struct Buffers;
  SurfaceSettings settings_;
  std::unique_ptr<Buffers> buffers_;
};

}  // namespace mpscave::render
