// Surface reconstruction: closed outward meshes of the right size and shape, flat still water, the 2D slab,
// bad input, cancellation, determinism, and agreement of the block rasteriser with OpenVDB's own.

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <thread>

#include "SurfaceTestSupport.hpp"
#include "mpscave/render/Surface.hpp"

namespace mpscave::render {
namespace {

using test::addParticle;
using test::emptySnapshot;
using test::latticeBall;
constexpr double kPi = 3.14159265358979323846;

struct Named {
  SurfaceSettings settings;
  std::string name;
  friend void PrintTo(const Named& n, std::ostream* os) { *os << n.name; }
};

SurfaceSettings with(SurfaceMethod method, Rasteriser rasteriser = Rasteriser::Blocks) {
  SurfaceSettings s = SurfaceSettings::forMethod(method);  // the method's defaults
  s.rasteriser = rasteriser;
  return s;
}

class BallTest : public ::testing::TestWithParam<Named> {};

// A ball of particles on a lattice: closed, outward, the particles' volume, round.
TEST_P(BallTest, ClosedOutwardRightVolumeRound) {
  const double l0 = 0.01, radius = 12 * l0;
  const Eigen::Vector3d centre(0.3, -0.2, 0.5);
  const sim::Snapshot snap = latticeBall(l0, radius, centre);
  SurfaceReconstructor reconstructor(GetParam().settings);
  const auto surface = reconstructor.reconstruct(snap);
  ASSERT_TRUE(surface);
  const TriangleMesh& m = surface->mesh;
  ASSERT_GT(m.triangleCount(), 1000u);

  const TopologyDefects defects = topologyDefects(m);
  EXPECT_EQ(defects.openEdges, 0u) << "edges not shared by exactly two triangles";
  EXPECT_EQ(defects.inconsistentEdges, 0u) << "edges used twice in the same direction";

  // Every face and every vertex normal points away from the centre.
  std::size_t inwardFaces = 0, inwardNormals = 0;
  for (std::size_t t = 0; t < m.triangleCount(); ++t) {
    const Eigen::Vector3d c = (m.positions[m.indices[3 * t]] + m.positions[m.indices[3 * t + 1]] +
                               m.positions[m.indices[3 * t + 2]])
                                  .cast<double>() /
                              3.0;
    if (test::faceNormal(m, t).dot(c - centre) <= 0) ++inwardFaces;
  }
  for (std::size_t v = 0; v < m.vertexCount(); ++v) {
    EXPECT_NEAR(m.normals[v].norm(), 1.0f, 1e-4f);
    if (m.normals[v].cast<double>().dot(m.positions[v].cast<double>() - centre) <= 0) ++inwardNormals;
  }
  EXPECT_EQ(inwardFaces, 0u);
  EXPECT_EQ(inwardNormals, 0u);

  const double particleVolume = snap.size() * l0 * l0 * l0;
  const double volume = enclosedVolume(m);
  EXPECT_NEAR(volume / particleVolume, 1.0, 0.05)
      << "mesh " << volume << " m^3, particles " << particleVolume;

  // The ball's radius: that of a sphere holding the particles' volume.
  const double ballRadius = std::cbrt(3.0 * particleVolume / (4.0 * kPi));
  double worst = 0.0;
  for (const auto& p : m.positions)
    worst = std::max(worst, std::abs((p.cast<double>() - centre).norm() - ballRadius));
  EXPECT_LT(worst, 0.5 * l0) << "a vertex lies " << worst / l0 << " l0 off the ball's radius";
  std::printf("[ %s ] %zu particles: volume %+.2f %%, worst vertex %.2f l0, %zu triangles, %.1f ms\n",
              GetParam().name.c_str(), snap.size(), 100.0 * (volume / particleVolume - 1.0), worst / l0,
              m.triangleCount(), surface->times.total());
}

INSTANTIATE_TEST_SUITE_P(Methods, BallTest,
                         ::testing::Values(Named{SurfaceSettings{}, "default"},
                                           Named{with(SurfaceMethod::Smooth, Rasteriser::OpenVdb),
                                                 "openvdb_smooth"}),
                         [](const auto& param) { return param.param.name; });

// The union of spheres, with the radius that closes the lattice's gaps (0.9 l0), is closed and outward
// too, but stands further out than the particles' volume: its known overestimate, measured here so that
// the figure in docs/water-surface.md stays true.
TEST(Surface, SpheresBallIsClosedAndOverestimatesAsDocumented) {
  const double l0 = 0.01, radius = 12 * l0;
  const sim::Snapshot snap = latticeBall(l0, radius, Eigen::Vector3d::Zero());
  for (Rasteriser r : {Rasteriser::Blocks, Rasteriser::OpenVdb}) {
    const auto surface = SurfaceReconstructor(with(SurfaceMethod::Spheres, r)).reconstruct(snap);
    ASSERT_TRUE(surface);
    const TriangleMesh& m = surface->mesh;
    EXPECT_TRUE(topologyDefects(m).closedAndConsistent());
    std::size_t inward = 0;
    for (std::size_t v = 0; v < m.vertexCount(); ++v)
      if (m.normals[v].dot(m.positions[v]) <= 0) ++inward;
    EXPECT_EQ(inward, 0u);
    const double excess = enclosedVolume(m) / (snap.size() * l0 * l0 * l0) - 1.0;
    EXPECT_GT(excess, 0.06) << toString(r);
    EXPECT_LT(excess, 0.11) << toString(r);
  }
}

/// A still slab of water: the particles of a simulation at rest sit on a lattice, slightly disordered.
sim::Snapshot stillSlab(double l0, int nx, int ny, int nz, double jitter) {
  sim::Snapshot s = emptySnapshot(3, l0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k)
        addParticle(
            s, (l0 * Eigen::Vector3d(i + 0.5 + u(rng), j + 0.5 + u(rng), k + 0.5 + u(rng))).cast<float>());
  return s;
}

class SlabTest : public ::testing::TestWithParam<Named> {};

TEST_P(SlabTest, TopSurfaceIsFlat) {
  const double l0 = 0.01;
  const int nx = 30, ny = 30, nz = 10;
  const sim::Snapshot snap = stillSlab(l0, nx, ny, nz, 0.05);
  SurfaceReconstructor reconstructor(GetParam().settings);
  const auto surface = reconstructor.reconstruct(snap);
  ASSERT_TRUE(surface);
  // Heights of the top surface's vertices, away from the slab's edges (3 l0).
  double sum = 0.0, sum2 = 0.0;
  std::size_t count = 0;
  for (std::size_t v = 0; v < surface->mesh.vertexCount(); ++v) {
    const Eigen::Vector3f& p = surface->mesh.positions[v];
    if (p.z() < 0.5 * nz * l0) continue;
    if (p.x() < 3 * l0 || p.x() > (nx - 3) * l0 || p.y() < 3 * l0 || p.y() > (ny - 3) * l0) continue;
    sum += p.z();
    sum2 += p.z() * p.z();
    ++count;
  }
  ASSERT_GT(count, 100u);
  const double mean = sum / count;
  const double sd = std::sqrt(std::max(0.0, sum2 / count - mean * mean));
  EXPECT_LT(sd, 0.1 * l0) << "top surface height spread " << sd / l0 << " l0";
  // Still water's surface lies half a spacing above the top particle layer.
  EXPECT_NEAR(mean, nz * l0, 0.25 * l0);
  std::printf("[ %s ] top height %.3f l0 above the top layer, sd %.4f l0 over %zu vertices\n",
              GetParam().name.c_str(), (mean - (nz - 0.5) * l0) / l0, sd / l0, count);
}

INSTANTIATE_TEST_SUITE_P(Methods, SlabTest,
                         ::testing::Values(Named{SurfaceSettings{}, "default"},
                                           Named{with(SurfaceMethod::Spheres), "spheres"},
                                           Named{with(SurfaceMethod::Smooth), "smooth"}),
                         [](const auto& param) { return param.param.name; });

TEST(Surface, EmptySnapshotGivesEmptyMesh) {
  SurfaceReconstructor reconstructor;
  auto surface = reconstructor.reconstruct(emptySnapshot(3, 0.01));
  ASSERT_TRUE(surface);
  EXPECT_TRUE(surface->mesh.empty());
  EXPECT_EQ(surface->mesh.vertexCount(), 0u);
  EXPECT_EQ(surface->levelSet->activeVoxelCount(), 0u);

  // Wall and dummy particles are not water.
  sim::Snapshot walls = emptySnapshot(3, 0.01);
  for (int i = 0; i < 100; ++i) {
    addParticle(walls, Eigen::Vector3f(0.01f * i, 0, 0), sim::ParticleType::Wall);
    addParticle(walls, Eigen::Vector3f(0.01f * i, 0.01f, 0), sim::ParticleType::Dummy);
  }
  surface = reconstructor.reconstruct(walls);
  ASSERT_TRUE(surface);
  EXPECT_TRUE(surface->mesh.empty());
  EXPECT_EQ(surface->particles, 0u);
}

TEST(Surface, NonFiniteParticleIsRejectedByName) {
  sim::Snapshot snap = latticeBall(0.01, 0.05, Eigen::Vector3d::Zero());
  snap.positions[17].y() = std::numeric_limits<float>::quiet_NaN();
  SurfaceReconstructor reconstructor;
  try {
    reconstructor.reconstruct(snap);
    FAIL() << "expected SurfaceInputError";
  } catch (const SurfaceInputError& e) {
    EXPECT_NE(std::string(e.what()).find("particle 17"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("non-finite"), std::string::npos) << e.what();
  }
  snap.positions[17].y() = std::numeric_limits<float>::infinity();
  EXPECT_THROW(reconstructor.reconstruct(snap), SurfaceInputError);
  // A NaN on a wall particle does not matter: walls are not meshed.
  snap.positions[17].y() = 0.0f;
  addParticle(snap, Eigen::Vector3f(std::nanf(""), 0, 0), sim::ParticleType::Wall);
  EXPECT_TRUE(reconstructor.reconstruct(snap));
}

TEST(Surface, ParticlesBeyondTheVoxelsReachAreRejected) {
  // Block keys hold +-2^20 blocks of 8 voxels an axis: at l0 = 0.01 m (voxels of 1 l0) about 84 km.
  sim::Snapshot snap = latticeBall(0.01, 0.05, Eigen::Vector3d::Zero());
  SurfaceReconstructor reconstructor;
  const std::size_t ball = reconstructor.reconstruct(snap)->mesh.indices.size();
  const sim::Snapshot high = latticeBall(0.01, 0.05, Eigen::Vector3d(0, 0, 1e4));  // 10 km up: meshed
  for (std::size_t i = 0; i < high.size(); ++i)
    addParticle(snap, high.positions[i], sim::ParticleType::Fluid);
  EXPECT_GT(reconstructor.reconstruct(snap)->mesh.indices.size(), ball);
  for (const Eigen::Vector3f& far : {Eigen::Vector3f(1e6f, 0, 0), Eigen::Vector3f(0, -1e5f, 0)}) {
    sim::Snapshot s = snap;
    addParticle(s, far, sim::ParticleType::Fluid);
    try {
      reconstructor.reconstruct(s);
      FAIL() << "expected SurfaceInputError for a particle at " << far.transpose();
    } catch (const SurfaceInputError& e) {
      EXPECT_NE(std::string(e.what()).find("cannot be meshed at this voxel size"), std::string::npos)
          << e.what();
    }
  }
}

TEST(Surface, BadSettingsAreRejected) {
  SurfaceSettings s;
  s.voxelSize = 0.0;
  EXPECT_THROW(SurfaceReconstructor(s).reconstruct(latticeBall(0.01, 0.03, {0, 0, 0})),
               std::invalid_argument);
  s = SurfaceSettings{};
  s.searchRadius = 0.5 * s.particleRadius;
  EXPECT_THROW(SurfaceReconstructor(s).reconstruct(latticeBall(0.01, 0.03, {0, 0, 0})),
               std::invalid_argument);
}

TEST(Surface, CancelledReconstructionReturnsNothing) {
  const sim::Snapshot snap = latticeBall(0.01, 0.1, Eigen::Vector3d::Zero());
  SurfaceReconstructor reconstructor;
  std::atomic<bool> cancel{true};
  EXPECT_FALSE(reconstructor.reconstruct(snap, &cancel));
  // A flag raised while the work runs stops it too (the work takes far longer than the flag's delay).
  const sim::Snapshot big = latticeBall(0.01, 0.3, Eigen::Vector3d::Zero());
  cancel = false;
  std::thread raiser([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    cancel = true;
  });
  const auto started = std::chrono::steady_clock::now();
  const auto result = reconstructor.reconstruct(big, &cancel);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  raiser.join();
  EXPECT_FALSE(result) << "finished in " << ms << " ms before the flag was seen";
  // And the reconstructor still works afterwards.
  cancel = false;
  EXPECT_TRUE(reconstructor.reconstruct(snap, &cancel));
}

TEST(Surface, SameMeshOnEveryRunAndThreadCount) {
  const sim::Snapshot snap = latticeBall(0.01, 0.1, Eigen::Vector3d(0.01, 0.02, 0.03), 0.2);
  TriangleMesh meshes[2];
  for (int threads = 1; threads <= 2; ++threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    meshes[threads - 1] = SurfaceReconstructor().reconstruct(snap)->mesh;
  }
  ASSERT_EQ(meshes[0].positions.size(), meshes[1].positions.size());
  EXPECT_EQ(meshes[0].indices, meshes[1].indices);
  for (std::size_t v = 0; v < meshes[0].positions.size(); ++v)
    ASSERT_EQ(meshes[0].positions[v], meshes[1].positions[v]);
}

// The 2D simulation shown as a slab: a disc of particles extruded to the configured thickness.
TEST(Surface, PlanarSnapshotBecomesASlab) {
  const double l0 = 0.01, radius = 15 * l0, thickness = 0.08;
  sim::Snapshot snap = emptySnapshot(2, l0);
  for (int i = -16; i < 16; ++i)
    for (int j = -16; j < 16; ++j) {
      const Eigen::Vector2d q = l0 * Eigen::Vector2d(i + 0.5, j + 0.5);
      if (q.norm() <= radius) addParticle(snap, Eigen::Vector3f(q.x(), q.y(), 0.0f));
    }
  SurfaceSettings settings;
  settings.slabThickness = thickness;
  const auto surface = SurfaceReconstructor(settings).reconstruct(snap);
  ASSERT_TRUE(surface);
  const TriangleMesh& m = surface->mesh;
  EXPECT_TRUE(topologyDefects(m).closedAndConsistent());
  float zMin = 1, zMax = -1;
  for (const auto& p : m.positions) {
    zMin = std::min(zMin, p.z());
    zMax = std::max(zMax, p.z());
  }
  EXPECT_NEAR(zMax, 0.5 * thickness, 0.1 * l0);
  EXPECT_NEAR(zMin, -0.5 * thickness, 0.1 * l0);
  const double expected = snap.size() * l0 * l0 * thickness;
  EXPECT_NEAR(enclosedVolume(m) / expected, 1.0, 0.05);
}

// The block rasteriser computes the same union-of-spheres field as openvdb::tools::ParticlesToLevelSet.
TEST(Surface, BlockSpheresMatchOpenVdb) {
  const double l0 = 0.01;
  const sim::Snapshot snap = latticeBall(l0, 8 * l0, Eigen::Vector3d(0.1, 0.2, 0.3), 0.2);
  SurfaceSettings s = with(SurfaceMethod::Spheres);
  s.smoothingPasses = 0;
  const auto ours = SurfaceReconstructor(s).reconstruct(snap);
  s.rasteriser = Rasteriser::OpenVdb;
  const auto theirs = SurfaceReconstructor(s).reconstruct(snap);
  ASSERT_TRUE(ours && theirs);
  const double h = ours->levelSet->voxelSize();
  // Sample along rays through the surface: both fields agree to a hundredth of a voxel in the band.
  std::size_t compared = 0;
  for (int k = 0; k < 200; ++k) {
    const double t = 2 * kPi * k / 200.0, p = std::acos(1.0 - 2.0 * (k + 0.5) / 200.0);
    const Eigen::Vector3d dir(std::sin(p) * std::cos(t), std::sin(p) * std::sin(t), std::cos(p));
    for (double r = 6 * l0; r < 10 * l0; r += 0.37 * h) {
      const Eigen::Vector3d x = Eigen::Vector3d(0.1, 0.2, 0.3) + r * dir;
      const double a = ours->levelSet->valueAt(x), b = theirs->levelSet->valueAt(x);
      if (std::abs(b) > 1.5 * h) continue;  // compare where both are well inside the band
      ASSERT_NEAR(a, b, 0.01 * h) << "at r = " << r / l0 << " l0";
      ++compared;
    }
  }
  EXPECT_GT(compared, 1000u);
}

/// True when a face of voxel cell c (the cube from voxel c to c + (1, 1, 1)) has its four corners'
/// signs alternating: a face crossed four times, which meshers may resolve differently.
bool hasAmbiguousFace(const LevelSet& levelSet, const std::array<int, 3>& c) {
  const double h = levelSet.voxelSize();
  auto inside = [&](int dx, int dy, int dz) {
    return levelSet.valueAt(h * Eigen::Vector3d(c[0] + dx, c[1] + dy, c[2] + dz)) < 0.0;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      bool s[4];
      for (int i = 0; i < 4; ++i) {
        int d[3];
        d[axis] = side;
        d[(axis + 1) % 3] = i == 1 || i == 2;
        d[(axis + 2) % 3] = i >= 2;
        s[i] = inside(d[0], d[1], d[2]);
      }
      if (s[0] == s[2] && s[1] == s[3] && s[0] != s[1]) return true;
    }
  return false;
}

// The project's mesher puts volumeToMesh's points (adaptivity 0) without its grid, on water with a body,
// a one-particle sheet and loose drops: as many triangles, a closed mesh, and the same vertices with the
// same normals, except in cells with a face crossed four times. There the mesher follows the bilinear
// interpolant's saddle (the asymptotic decider) and volumeToMesh its tables of sign patterns, so a cell
// may be one patch for one and two for the other.
TEST(Surface, BlockMesherGivesVolumeToMeshsMesh) {
  const double l0 = 0.01;
  sim::Snapshot snap = latticeBall(l0, 7 * l0, Eigen::Vector3d(0.02, -0.01, 0.03), 0.3);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  for (int i = 0; i < 14; ++i)  // a sheet one particle thick, slightly wavy
    for (int j = 0; j < 14; ++j)
      addParticle(snap,
                  l0 * Eigen::Vector3f(10 + i + u(rng), j - 7 + u(rng), 0.3f * std::sin(0.7f * i) + u(rng)));
  for (int d = 0; d < 12; ++d)  // drops, some in pairs
    addParticle(snap,
                l0 * Eigen::Vector3f(-12 + 1.7f * d + u(rng), 10 + (d % 3) * 1.4f + u(rng), 2 + u(rng)));
  for (SurfaceSettings s : {with(SurfaceMethod::Smooth), with(SurfaceMethod::Spheres)}) {
    const auto ours = SurfaceReconstructor(s).reconstruct(snap);
    s.mesher = Mesher::OpenVdb;
    const auto theirs = SurfaceReconstructor(s).reconstruct(snap);
    ASSERT_TRUE(ours && theirs);
    const TriangleMesh &a = ours->mesh, &b = theirs->mesh;
    const double h = ours->levelSet->voxelSize();
    EXPECT_TRUE(topologyDefects(a).closedAndConsistent()) << toString(s.method);
    EXPECT_EQ(a.triangleCount(), b.triangleCount()) << toString(s.method);
    // Their vertices by voxel cell; each of ours finds its twin within 1e-4 voxel.
    std::map<std::array<int, 3>, std::vector<std::size_t>> cells;
    auto cellOf = [h](const Eigen::Vector3f& p) {
      return std::array<int, 3>{static_cast<int>(std::floor(p.x() / h)),
                                static_cast<int>(std::floor(p.y() / h)),
                                static_cast<int>(std::floor(p.z() / h))};
    };
    for (std::size_t v = 0; v < b.vertexCount(); ++v) cells[cellOf(b.positions[v])].push_back(v);
    std::size_t matched = 0, ambiguous = 0, unexplained = 0;
    double worstNormal = 1.0;
    for (std::size_t v = 0; v < a.vertexCount(); ++v) {
      const auto c = cellOf(a.positions[v]);
      double best = 1e9;
      std::size_t twin = 0;
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            const auto it = cells.find({c[0] + dx, c[1] + dy, c[2] + dz});
            if (it == cells.end()) continue;
            for (std::size_t w : it->second) {
              const double d = (a.positions[v] - b.positions[w]).norm();
              if (d < best) best = d, twin = w;
            }
          }
      if (best <= 1e-4 * h) {
        ++matched;
        worstNormal = std::min(worstNormal, static_cast<double>(a.normals[v].dot(b.normals[twin])));
      } else if (hasAmbiguousFace(*ours->levelSet, c)) {
        ++ambiguous;
      } else {
        ++unexplained;
      }
    }
    EXPECT_EQ(unexplained, 0u) << toString(s.method);
    EXPECT_LT(ambiguous, a.vertexCount() / 100) << toString(s.method);
    EXPECT_LE(std::max(a.vertexCount(), b.vertexCount()) - matched, ambiguous) << toString(s.method);
    EXPECT_GT(worstNormal, 0.9999) << toString(s.method);
    // The quads are split along their shorter diagonal (volumeToMesh: always the same one), which moves
    // the enclosed volume of these small, curved pieces of water by about 0.1 %.
    EXPECT_NEAR(enclosedVolume(a) / enclosedVolume(b), 1.0, 2e-3) << toString(s.method);
    std::printf("[ %s ] %zu vertices (volumeToMesh %zu), %zu in cells with a face crossed four times\n",
                toString(s.method), a.vertexCount(), b.vertexCount(), ambiguous);
  }
}

TEST(Surface, LevelSetIsWrittenAsVdb) {
  const auto surface = SurfaceReconstructor().reconstruct(latticeBall(0.01, 0.05, Eigen::Vector3d::Zero()));
  ASSERT_TRUE(surface);
  const std::string path = ::testing::TempDir() + "/mpscave_surface_test.vdb";
  surface->levelSet->writeVdb(path);
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in);
  std::int64_t magic = 0;
  in.read(reinterpret_cast<char*>(&magic), sizeof(magic));
  EXPECT_EQ(magic, 0x56444220) << "not an OpenVDB file";  // OPENVDB_MAGIC, "VDB "
  in.seekg(0, std::ios::end);
  EXPECT_GT(in.tellg(), 1000);
  // OpenVDB reads it back: the same voxel size, band and values.
  const auto back = LevelSet::readVdb(path);
  EXPECT_EQ(back->voxelSize(), surface->levelSet->voxelSize());
  EXPECT_EQ(back->activeVoxelCount(), surface->levelSet->activeVoxelCount());
  for (double x = -0.06; x <= 0.06; x += 0.0037)
    EXPECT_EQ(back->valueAt({x, 0.001, -0.002}), surface->levelSet->valueAt({x, 0.001, -0.002}));
  EXPECT_THROW(LevelSet::readVdb(path + ".missing"), std::runtime_error);
}

}  // namespace
}  // namespace mpscave::render
