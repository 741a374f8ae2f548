#pragma once
// The frame renderer: water mesh, static scene meshes, a ground and a sky, or a particle view, drawn into
// off-screen targets for a list of views. Owns every GL object it uses; needs a GlContext (EGL off-screen, or GLX).
//
// Per frame: the meshes are uploaded when they changed and the sun's shadow map is drawn once; per view:
// the opaque pass (sky, ground, meshes), the water's back faces (thickness), the water's front faces
// (Fresnel mix of the reflected sky and the refracted opaque pass, Beer-Lambert absorption, sun
// highlight), multisampled and resolved, then encoded to sRGB.

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mpscave/render/Image.hpp"
#include "mpscave/render/TriangleMesh.hpp"
#include "mpscave/render/View.hpp"
#include "mpscave/sim/Snapshot.hpp"

namespace mpscave::render {

class GlContext;

/// A static mesh of the scene (tank, room, furniture) with one colour.
struct SceneMesh {
  std::string name;
  TriangleMesh mesh;
  Eigen::Vector3f colour{0.7f, 0.7f, 0.7f};  ///< linear albedo
};

struct RenderSettings {
  int samples = 4;                       ///< MSAA samples (llvmpipe gives at most 4)
  Eigen::Vector3f up{0.0f, 0.0f, 1.0f};  ///< world up: z in 3D scenes, y for 2D slabs
  /// Towards the sun, given as in a z-up world (normalised when used) and turned with `up`, so that one
  /// sun serves z-up scenes and y-up 2D slabs alike.
  Eigen::Vector3f sunDirection{0.4f, -0.3f, 0.85f};
  bool ground = true;  ///< a checkered ground plane through `groundOrigin`
  Eigen::Vector3f groundOrigin = Eigen::Vector3f::Zero();
  float checkerSize = 0.1f;    ///< m
  float groundExtent = 20.0f;  ///< m, half size
  Eigen::Vector3f waterAbsorption{
      2.2f, 0.7f,
      0.45f};  ///< 1/m per channel; clear water is ~0.45, 0.06, 0.02, raised so shallow tanks read as water
  Eigen::Vector3f waterTint{0.02f, 0.05f, 0.06f};  ///< colour scattered back by deep water (linear)
  float refractionStrength = 0.04f;  ///< screen-space offset of the refracted image per unit normal
  float exposure = 1.0f;
  bool shadows = true;
  int shadowMapSize = 2048;  ///< the sun's shadow map, texels a side (>= 16)
};

/// The shadow map's texels a side for views at `pixelScale` of their screens' pixels: 2048 at full size,
/// scaled with the pixels (so that a texel covers as many pixels at any scale) to the next power of two,
/// at least 512 (a coarser map would need a larger depth bias against self-shadowing).
inline int shadowMapSizeFor(double pixelScale) {
  int size = 512;
  while (size < 2048 && size < 2048.0 * pixelScale) size *= 2;
  return size;
}

/// How the particle view colours particles.
struct ParticleColouring {
  std::string field = "pressure";  ///< "pressure", "speed", "type", or any scalar field of the snapshot
  bool autoRange = true;           ///< the field's range over the shown particles
  float minimum = 0.0f, maximum = 1.0f;
  float pointSize = 0.0f;  ///< m; 0 = the snapshot's l0
  bool fluidOnly = false;
};

class Renderer {
 public:
  /// Loads and compiles the shaders from `shaderDir` (default: defaultShaderDirectory()). Throws
  /// std::runtime_error naming the shader file and the compiler's log.
  Renderer(GlContext& context, RenderSettings settings, std::string shaderDir = {});
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// The shaders folder: $MPSCAVE_SHADERS, else the source tree's shaders/ (compiled in), else
  /// ../share/mpscave/shaders next to the binary.
  static std::string defaultShaderDirectory();

  void setWater(const TriangleMesh& mesh);
  void setSceneMeshes(const std::vector<SceneMesh>& meshes);
  /// Meshes that move from frame to frame (kinematic bodies), drawn and shadowed with the scene's: replaced
  /// at every call, each in the buffers of the one before it.
  void setMovingMeshes(const std::vector<SceneMesh>& meshes);
  /// Shows particles instead of the water mesh (the particle view); the colour legend is drawn in each
  /// view's top-right corner. Throws std::invalid_argument for a field the snapshot does not have.
  void setParticles(const sim::Snapshot& snapshot, const ParticleColouring& colouring);
  void clearParticles();
  /// The range the particle colours span (after setParticles).
  std::pair<float, float> particleRange() const;

  /// Draws every view into its target and returns one image per target.
  std::vector<Image> renderFrame(const std::vector<View>& views, const std::vector<TargetSize>& targets);
  /// The same frame copied on the GPU into existing textures, one per target, of the targets' sizes and an
  /// RGBA8 or SRGB8_ALPHA8 format (OpenXR swapchain images): no read back. Bottom row first, as GL stores
  /// it; the bytes are those renderFrame returns.
  void renderFrameInto(const std::vector<View>& views, const std::vector<TargetSize>& targets,
                       const std::vector<std::uint32_t>& textures);

  const RenderSettings& settings() const;

 private:
  void drawFrame(const std::vector<View>& views, const std::vector<TargetSize>& targets);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace mpscave::render
