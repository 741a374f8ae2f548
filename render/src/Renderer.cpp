// The frame renderer (see Renderer.hpp for the passes). GL 4.5 core with direct state access; every GL
// object is owned by a gl::Object.

#include "mpscave/render/Renderer.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "GlObjects.hpp"
#include "mpscave/render/Camera.hpp"
#include "mpscave/render/EglContext.hpp"

#ifndef MPSCAVE_SHADER_DIR
#define MPSCAVE_SHADER_DIR ""
#endif

namespace mpscave::render {
namespace {

std::string readText(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw std::runtime_error("cannot read shader " + path + " (set MPSCAVE_SHADERS to the shaders folder)");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The shader text with `#include "name"` lines replaced by the named file of the same folder.
std::string withIncludes(const std::string& dir, const std::string& name) {
  std::istringstream in(readText(dir + "/" + name));
  std::string out, line;
  while (std::getline(in, line)) {
    const auto at = line.find("#include \"");
    if (at == 0) {
      const auto end = line.find('"', 10);
      out += withIncludes(dir, line.substr(10, end - 10)) + "\n";
    } else {
      out += line + "\n";
    }
  }
  return out;
}

/// A linked program with its uniform locations looked up once.
class Program {
 public:
  Program() = default;
  Program(const std::string& dir, const std::string& vertex, const std::string& fragment) {
    gl::Object vs = compile(dir, vertex, GL_VERTEX_SHADER), fs = compile(dir, fragment, GL_FRAGMENT_SHADER);
    program_ = gl::Object(gl::Kind::Program, glCreateProgram());
    glAttachShader(program_.get(), vs.get());
    glAttachShader(program_.get(), fs.get());
    glLinkProgram(program_.get());
    GLint ok = 0;
    glGetProgramiv(program_.get(), GL_LINK_STATUS, &ok);
    if (!ok)
      throw std::runtime_error("linking " + vertex + " + " + fragment +
                               " failed: " + log(program_.get(), true));
  }
  void use() const { glUseProgram(program_.get()); }
  GLint at(const char* name) {
    auto it = locations_.find(name);
    if (it == locations_.end())
      it = locations_.emplace(name, glGetUniformLocation(program_.get(), name)).first;
    return it->second;
  }
  void set(const char* n, int v) { glProgramUniform1i(program_.get(), at(n), v); }
  void set(const char* n, float v) { glProgramUniform1f(program_.get(), at(n), v); }
  void set(const char* n, const Eigen::Vector2f& v) {
    glProgramUniform2f(program_.get(), at(n), v.x(), v.y());
  }
  void set(const char* n, const Eigen::Vector3f& v) {
    glProgramUniform3f(program_.get(), at(n), v.x(), v.y(), v.z());
  }
  void set(const char* n, const Eigen::Matrix4f& m) {
    glProgramUniformMatrix4fv(program_.get(), at(n), 1, GL_FALSE, m.data());
  }

 private:
  static std::string log(GLuint object, bool program) {
    GLint length = 0;
    program ? glGetProgramiv(object, GL_INFO_LOG_LENGTH, &length)
            : glGetShaderiv(object, GL_INFO_LOG_LENGTH, &length);
    std::string text(static_cast<std::size_t>(std::max(length, 1)), '\0');
    program ? glGetProgramInfoLog(object, length, nullptr, text.data())
            : glGetShaderInfoLog(object, length, nullptr, text.data());
    return text;
  }
  static gl::Object compile(const std::string& dir, const std::string& name, GLenum kind) {
    const std::string source = withIncludes(dir, name);
    gl::Object shader(gl::Kind::Shader, glCreateShader(kind));
    const char* text = source.c_str();
    glShaderSource(shader.get(), 1, &text, nullptr);
    glCompileShader(shader.get());
    GLint ok = 0;
    glGetShaderiv(shader.get(), GL_COMPILE_STATUS, &ok);
    if (!ok)
      throw std::runtime_error("shader " + dir + "/" + name + " does not compile:\n" +
                               log(shader.get(), false));
    return shader;
  }
  gl::Object program_;
  std::map<std::string, GLint> locations_;
};

/// Triangles on the GPU: interleaved position + normal, 32-bit indices.
struct GpuMesh {
  gl::Object vao, vbo, ebo;
  GLsizei indexCount = 0;
  Eigen::Vector3f colour{0.7f, 0.7f, 0.7f};
  Eigen::AlignedBox3f bounds;
  bool checker = false;
};

/// Fills `g` with the mesh. The buffer and vertex-array names are made once and reused, so that a mesh
/// replaced every frame (the live water) costs one data upload, not new GL objects.
void upload(const TriangleMesh& m, GpuMesh& g) {
  std::vector<float> interleaved(m.vertexCount() * 6);
  g.bounds.setEmpty();
  for (std::size_t i = 0; i < m.vertexCount(); ++i) {
    for (int a = 0; a < 3; ++a) interleaved[6 * i + a] = m.positions[i][a];
    for (int a = 0; a < 3; ++a) interleaved[6 * i + 3 + a] = m.normals[i][a];
    g.bounds.extend(m.positions[i]);
  }
  if (!g.vao) {
    g.vao = gl::vertexArray();
    g.vbo = gl::buffer();
    g.ebo = gl::buffer();
    glVertexArrayVertexBuffer(g.vao.get(), 0, g.vbo.get(), 0, 6 * sizeof(float));
    glVertexArrayElementBuffer(g.vao.get(), g.ebo.get());
    for (GLuint a = 0; a < 2; ++a) {
      glEnableVertexArrayAttrib(g.vao.get(), a);
      glVertexArrayAttribFormat(g.vao.get(), a, 3, GL_FLOAT, GL_FALSE, a * 3 * sizeof(float));
      glVertexArrayAttribBinding(g.vao.get(), a, 0);
    }
  }
  glNamedBufferData(g.vbo.get(), static_cast<GLsizeiptr>(interleaved.size() * sizeof(float)),
                    interleaved.data(), GL_STATIC_DRAW);
  glNamedBufferData(g.ebo.get(), static_cast<GLsizeiptr>(m.indices.size() * sizeof(std::uint32_t)),
                    m.indices.data(), GL_STATIC_DRAW);
  g.indexCount = static_cast<GLsizei>(m.indices.size());
}

GpuMesh upload(const TriangleMesh& m) {
  GpuMesh g;
  upload(m, g);
  return g;
}

void draw(const GpuMesh& g) {
  if (g.indexCount == 0) return;
  glBindVertexArray(g.vao.get());
  glDrawElements(GL_TRIANGLES, g.indexCount, GL_UNSIGNED_INT, nullptr);
}

/// Two unit vectors spanning the plane perpendicular to `up`.
std::pair<Eigen::Vector3f, Eigen::Vector3f> planeAxes(const Eigen::Vector3f& up) {
  const Eigen::Vector3f helper =
      std::abs(up.x()) < 0.9f ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitY();
  const Eigen::Vector3f a = (helper - up * up.dot(helper)).normalized();
  return {a, up.cross(a)};
}

TriangleMesh groundQuad(const RenderSettings& s) {
  const Eigen::Vector3f up = s.up.normalized();
  const auto [a, b] = planeAxes(up);
  TriangleMesh m;
  const float e = s.groundExtent;
  for (const auto& [u, v] : std::array<std::pair<float, float>, 4>{{{-e, -e}, {e, -e}, {e, e}, {-e, e}}}) {
    m.positions.push_back(s.groundOrigin + u * a + v * b);
    m.normals.push_back(up);
  }
  m.indices = {0, 1, 2, 0, 2, 3};
  return m;
}

// A 5 x 7 pixel font for the legend's numbers: "0123456789.-+e", one row of 5 bits per line, top first.
constexpr const char* kGlyphs = "0123456789.-+e";
constexpr std::uint8_t kFont[14][7] = {
    {14, 17, 19, 21, 25, 17, 14}, {4, 12, 4, 4, 4, 4, 14},   {14, 17, 1, 2, 4, 8, 31},
    {31, 2, 4, 2, 1, 17, 14},     {2, 6, 10, 18, 31, 2, 2},  {31, 16, 30, 1, 1, 17, 14},
    {6, 8, 16, 30, 17, 17, 14},   {31, 1, 2, 4, 8, 8, 8},    {14, 17, 17, 14, 17, 17, 14},
    {14, 17, 17, 15, 1, 2, 12},   {0, 0, 0, 0, 0, 12, 12},   {0, 0, 0, 31, 0, 0, 0},
    {0, 4, 4, 31, 4, 4, 0},       {0, 0, 14, 17, 31, 16, 14}};

/// Off-screen buffers of one view size: multisampled colour + depth, their resolve, the water's back faces.
struct ViewBuffers {
  int width = 0, height = 0, samples = 0;
  gl::Object msaa, msaaColour, msaaDepth;
  gl::Object resolve, resolveColour, resolveDepth;
  gl::Object back, backDepth;

  void ensure(int w, int h, int s) {
    if (w == width && h == height && s == samples) return;
    width = w;
    height = h;
    samples = s;
    msaa = gl::framebuffer();
    msaaColour = gl::renderbuffer();
    msaaDepth = gl::renderbuffer();
    glNamedRenderbufferStorageMultisample(msaaColour.get(), s > 1 ? s : 0, GL_RGBA16F, w, h);
    glNamedRenderbufferStorageMultisample(msaaDepth.get(), s > 1 ? s : 0, GL_DEPTH_COMPONENT24, w, h);
    glNamedFramebufferRenderbuffer(msaa.get(), GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaaColour.get());
    glNamedFramebufferRenderbuffer(msaa.get(), GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msaaDepth.get());
    resolve = gl::framebuffer();
    resolveColour = texture2d(GL_RGBA16F, w, h);
    resolveDepth = texture2d(GL_DEPTH_COMPONENT24, w, h);
    glNamedFramebufferTexture(resolve.get(), GL_COLOR_ATTACHMENT0, resolveColour.get(), 0);
    glNamedFramebufferTexture(resolve.get(), GL_DEPTH_ATTACHMENT, resolveDepth.get(), 0);
    back = gl::framebuffer();
    backDepth = texture2d(GL_DEPTH_COMPONENT24, w, h);
    glNamedFramebufferTexture(back.get(), GL_DEPTH_ATTACHMENT, backDepth.get(), 0);
    glNamedFramebufferDrawBuffer(back.get(), GL_NONE);
    for (GLuint fb : {msaa.get(), resolve.get(), back.get()})
      if (glCheckNamedFramebufferStatus(fb, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        throw std::runtime_error("view framebuffer incomplete (" + std::to_string(w) + "x" +
                                 std::to_string(h) + ")");
  }
  void resolveToTextures() const {
    glBlitNamedFramebuffer(msaa.get(), resolve.get(), 0, 0, width, height, 0, 0, width, height,
                           GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT, GL_NEAREST);
  }
  static gl::Object texture2d(GLenum format, int w, int h) {
    gl::Object t = gl::texture(GL_TEXTURE_2D);
    glTextureStorage2D(t.get(), 1, format, w, h);
    glTextureParameteri(t.get(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(t.get(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(t.get(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTextureParameteri(t.get(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    return t;
  }
};

struct TargetBuffer {
  int width = 0, height = 0;
  gl::Object fbo, colour;
};

}  // namespace

struct Renderer::Impl {
  GlContext* context;
  RenderSettings settings;
  std::string shaderDir;
  Program sky, opaque, depth, water, particles, legend, present;
  gl::Object emptyVao;  // for the full-screen triangle
  std::vector<GpuMesh> meshes;
  std::vector<GpuMesh> moving;  // kinematic bodies, replaced every frame
  GpuMesh ground, waterMesh;
  bool haveWater = false;
  // Particle view
  gl::Object particleVao, particleVbo;
  GLsizei particleCount = 0;
  float particleDiameter = 0.01f, rangeMin = 0.0f, rangeMax = 1.0f;
  bool categorical = false, showParticles = false;
  Eigen::AlignedBox3f particleBounds;
  gl::Object legendVao, legendVbo, font;
  // Shadow map
  gl::Object shadowFbo, shadowMap;
  Eigen::Matrix4f lightViewProjection = Eigen::Matrix4f::Identity();
  ViewBuffers view;
  std::vector<TargetBuffer> targets;

  Eigen::Vector3f sun() const {
    return Eigen::Quaternionf::FromTwoVectors(Eigen::Vector3f::UnitZ(), up()) *
           settings.sunDirection.normalized();
  }
  Eigen::Vector3f up() const { return settings.up.normalized(); }

  void shadowPass() {
    Eigen::AlignedBox3f box;
    for (const auto& m : meshes) box.extend(m.bounds);
    for (const auto& m : moving) box.extend(m.bounds);
    if (haveWater && !showParticles) box.extend(waterMesh.bounds);
    if (showParticles) box.extend(particleBounds);
    if (box.isEmpty() || !settings.shadows) return;
    const Eigen::Vector3f centre = box.center();
    const float radius = std::max(0.5f * box.diagonal().norm(), 1e-3f);
    const Eigen::Vector3f s = sun();
    const Eigen::Vector3f helper = std::abs(s.dot(up())) > 0.99f ? planeAxes(up()).first : up();
    const Eigen::Matrix4f lightView = lookAt(centre + 2.0f * radius * s, centre, helper);
    Eigen::Matrix4f ortho = Eigen::Matrix4f::Identity();
    ortho(0, 0) = ortho(1, 1) = 1.0f / radius;
    ortho(2, 2) = -2.0f / (4.0f * radius);
    ortho(2, 3) = -1.0f;  // depth 0 .. 4 radius from the light
    lightViewProjection = ortho * lightView;
    glBindFramebuffer(GL_FRAMEBUFFER, shadowFbo.get());
    glViewport(0, 0, settings.shadowMapSize, settings.shadowMapSize);
    glClear(GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    depth.use();
    depth.set("uViewProjection", lightViewProjection);
    depth.set("uView", lightView);
    depth.set("uLightViewProjection", lightViewProjection);
    for (const auto& m : meshes) draw(m);
    for (const auto& m : moving) draw(m);
    if (haveWater && !showParticles) draw(waterMesh);
  }

  void setLighting(Program& p) {
    p.set("uSunDirection", sun());
    p.set("uUp", up());
  }
  void setCamera(Program& p, const View& v) {
    p.set("uViewProjection", Eigen::Matrix4f(v.projection * v.view));
    p.set("uView", v.view);
    p.set("uLightViewProjection", lightViewProjection);
  }

  void opaquePass(const View& v, const Eigen::Vector3f& eye) {
    glBindFramebuffer(GL_FRAMEBUFFER, view.msaa.get());
    glViewport(0, 0, view.width, view.height);
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    // Sky, behind everything.
    glDisable(GL_DEPTH_TEST);
    sky.use();
    setLighting(sky);
    sky.set("uInverseViewProjection", Eigen::Matrix4f((v.projection * v.view).inverse()));
    sky.set("uEye", eye);
    glBindVertexArray(emptyVao.get());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    opaque.use();
    setLighting(opaque);
    setCamera(opaque, v);
    glBindTextureUnit(3, shadowMap.get());
    opaque.set("uShadowMap", 3);
    opaque.set("uShadows", settings.shadows ? 1 : 0);
    const auto [a, b] = planeAxes(up());
    opaque.set("uAxisA", a);
    opaque.set("uAxisB", b);
    opaque.set("uCheckerSize", settings.checkerSize);
    if (settings.ground) {
      opaque.set("uChecker", 1);
      opaque.set("uColour", Eigen::Vector3f(1, 1, 1));
      draw(ground);
    }
    opaque.set("uChecker", 0);
    for (const auto& m : meshes) {
      opaque.set("uColour", m.colour);
      draw(m);
    }
    for (const auto& m : moving) {
      opaque.set("uColour", m.colour);
      draw(m);
    }
    if (showParticles && particleCount > 0) {
      glEnable(GL_PROGRAM_POINT_SIZE);
      particles.use();
      setCamera(particles, v);
      particles.set("uProjection", v.projection);
      particles.set("uDiameter", particleDiameter);
      particles.set("uViewportHeight", static_cast<float>(view.height));
      particles.set("uMinimum", rangeMin);
      particles.set("uMaximum", rangeMax);
      particles.set("uCategorical", categorical ? 1 : 0);
      glBindVertexArray(particleVao.get());
      glDrawArrays(GL_POINTS, 0, particleCount);
    }
  }

  void waterPass(const View& v, const Eigen::Vector3f& eye) {
    if (!haveWater || showParticles || waterMesh.indexCount == 0) return;
    view.resolveToTextures();
    // Back faces: where the ray leaves the water.
    glBindFramebuffer(GL_FRAMEBUFFER, view.back.get());
    glClear(GL_DEPTH_BUFFER_BIT);
    glEnable(GL_CULL_FACE);
    glCullFace(GL_FRONT);
    depth.use();
    setCamera(depth, v);
    draw(waterMesh);
    // Front faces over the opaque pass.
    glBindFramebuffer(GL_FRAMEBUFFER, view.msaa.get());
    glCullFace(GL_BACK);
    water.use();
    setLighting(water);
    setCamera(water, v);
    water.set("uProjection", v.projection);
    water.set("uEye", eye);
    water.set("uViewportSize", Eigen::Vector2f(view.width, view.height));
    water.set("uAbsorption", settings.waterAbsorption);
    water.set("uTint", settings.waterTint);
    water.set("uRefraction", settings.refractionStrength);
    glBindTextureUnit(0, view.resolveColour.get());
    glBindTextureUnit(1, view.resolveDepth.get());
    glBindTextureUnit(2, view.backDepth.get());
    glBindTextureUnit(3, shadowMap.get());
    water.set("uSceneColour", 0);
    water.set("uSceneDepth", 1);
    water.set("uBackDepth", 2);
    water.set("uShadowMap", 3);
    water.set("uShadows", settings.shadows ? 1 : 0);
    draw(waterMesh);
    glDisable(GL_CULL_FACE);
  }

  /// The colour bar and its numbers in the view's top-right corner (particle view).
  void legendPass() {
    if (!showParticles) return;
    const float w = static_cast<float>(view.width), h = static_cast<float>(view.height);
    const float scale = std::max(1.0f, std::floor(h / 256.0f));
    const float barW = 10 * scale, barH = std::round(0.4f * h), right = w - 8 * scale,
                top = 8 * scale + 8 * scale;
    const float glyphW = 5 * scale, glyphH = 7 * scale, advance = 6 * scale;
    std::vector<float> quads;  // x, y, u, v per vertex, 6 vertices per quad
    auto quad = [&](float x0, float y0, float x1, float y1, float u0, float v0, float u1, float v1) {
      const float q[6][4] = {{x0, y0, u0, v0}, {x1, y0, u1, v0}, {x1, y1, u1, v1},
                             {x0, y0, u0, v0}, {x1, y1, u1, v1}, {x0, y1, u0, v1}};
      for (const auto& c : q) quads.insert(quads.end(), c, c + 4);
    };
    char maxText[32], minText[32];
    std::snprintf(maxText, sizeof(maxText), "%.3g", static_cast<double>(rangeMax));
    std::snprintf(minText, sizeof(minText), "%.3g", static_cast<double>(rangeMin));
    const float textW = advance * static_cast<float>(std::max(std::strlen(maxText), std::strlen(minText)));
    const float panelX = right - barW - 6 * scale - textW - 4 * scale;
    quad(panelX, top - 8 * scale, w - 2 * scale, top + barH + 8 * scale, 0, 0, 0, 0);  // panel
    quad(right - barW, top, right, top + barH, 0, 1, 1, 0);                            // bar
    auto text = [&](const char* s, float y) {
      float x = right - barW - 6 * scale - advance * static_cast<float>(std::strlen(s));
      for (const char* c = s; *c; ++c, x += advance) {
        const char* g = std::strchr(kGlyphs, *c);
        if (!g || !*c) continue;
        const float u0 = static_cast<float>(g - kGlyphs) / 14.0f, u1 = u0 + 5.0f / 70.0f;
        quad(x, y, x + glyphW, y + glyphH, u0, 0, u1, 1);
      }
    };
    text(maxText, top);
    text(minText, top + barH - glyphH);
    glNamedBufferData(legendVbo.get(), static_cast<GLsizeiptr>(quads.size() * sizeof(float)), quads.data(),
                      GL_STREAM_DRAW);
    glDisable(GL_DEPTH_TEST);
    legend.use();
    legend.set("uViewportSize", Eigen::Vector2f(w, h));
    legend.set("uCategorical", categorical ? 1 : 0);
    glBindTextureUnit(4, font.get());
    legend.set("uFont", 4);
    glBindVertexArray(legendVao.get());
    legend.set("uMode", 2);
    glDrawArrays(GL_TRIANGLES, 0, 6);
    legend.set("uMode", 0);
    glDrawArrays(GL_TRIANGLES, 6, 6);
    legend.set("uMode", 1);
    glDrawArrays(GL_TRIANGLES, 12, static_cast<GLsizei>(quads.size() / 4 - 12));
    glEnable(GL_DEPTH_TEST);
  }

  void presentPass(const View& v, TargetBuffer& t) {
    view.resolveToTextures();
    glBindFramebuffer(GL_FRAMEBUFFER, t.fbo.get());
    // Viewports count from the top-left; GL's from the bottom-left.
    glViewport(v.viewport.x, t.height - v.viewport.y - v.viewport.height, v.viewport.width,
               v.viewport.height);
    glDisable(GL_DEPTH_TEST);
    present.use();
    glBindTextureUnit(0, view.resolveColour.get());
    present.set("uImage", 0);
    present.set("uExposure", settings.exposure);
    glBindVertexArray(emptyVao.get());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glEnable(GL_DEPTH_TEST);
  }
};

Renderer::Renderer(GlContext& context, RenderSettings settings, std::string shaderDir)
    : impl_(std::make_unique<Impl>()) {
  Impl& r = *impl_;
  r.context = &context;
  r.settings = settings;
  r.settings.samples = std::clamp(settings.samples, 1, std::max(1, context.maxSamples()));
  r.settings.shadowMapSize = std::max(16, settings.shadowMapSize);
  r.shaderDir = shaderDir.empty() ? defaultShaderDirectory() : shaderDir;
  r.sky = Program(r.shaderDir, "fullscreen.vert", "sky.frag");
  r.opaque = Program(r.shaderDir, "mesh.vert", "opaque.frag");
  r.depth = Program(r.shaderDir, "mesh.vert", "depth.frag");
  r.water = Program(r.shaderDir, "mesh.vert", "water.frag");
  r.particles = Program(r.shaderDir, "particles.vert", "particles.frag");
  r.legend = Program(r.shaderDir, "legend.vert", "legend.frag");
  r.present = Program(r.shaderDir, "fullscreen.vert", "present.frag");
  r.emptyVao = gl::vertexArray();
  r.ground = upload(groundQuad(r.settings));

  r.shadowMap = gl::texture(GL_TEXTURE_2D);
  glTextureStorage2D(r.shadowMap.get(), 1, GL_DEPTH_COMPONENT24, r.settings.shadowMapSize,
                     r.settings.shadowMapSize);
  glTextureParameteri(r.shadowMap.get(), GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTextureParameteri(r.shadowMap.get(), GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTextureParameteri(r.shadowMap.get(), GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTextureParameteri(r.shadowMap.get(), GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glTextureParameteri(r.shadowMap.get(), GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
  glTextureParameteri(r.shadowMap.get(), GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
  r.shadowFbo = gl::framebuffer();
  glNamedFramebufferTexture(r.shadowFbo.get(), GL_DEPTH_ATTACHMENT, r.shadowMap.get(), 0);
  glNamedFramebufferDrawBuffer(r.shadowFbo.get(), GL_NONE);
  // Clear the shadow map once so that a frame without casters samples "lit".
  glBindFramebuffer(GL_FRAMEBUFFER, r.shadowFbo.get());
  glClear(GL_DEPTH_BUFFER_BIT);

  // Legend: a font texture (14 glyphs of 5 x 7 in one row) and a vertex buffer of quads.
  std::vector<std::uint8_t> pixels(70 * 7, 0);
  for (int g = 0; g < 14; ++g)
    for (int y = 0; y < 7; ++y)
      for (int x = 0; x < 5; ++x)
        if (kFont[g][y] & (16 >> x)) pixels[static_cast<std::size_t>(y) * 70 + g * 5 + x] = 255;
  r.font = gl::texture(GL_TEXTURE_2D);
  glTextureStorage2D(r.font.get(), 1, GL_R8, 70, 7);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTextureSubImage2D(r.font.get(), 0, 0, 0, 70, 7, GL_RED, GL_UNSIGNED_BYTE, pixels.data());
  glTextureParameteri(r.font.get(), GL_TEXTURE_MIN_FILTER, GL_NEAREST);
  glTextureParameteri(r.font.get(), GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  r.legendVao = gl::vertexArray();
  r.legendVbo = gl::buffer();
  glVertexArrayVertexBuffer(r.legendVao.get(), 0, r.legendVbo.get(), 0, 4 * sizeof(float));
  for (GLuint a = 0; a < 2; ++a) {
    glEnableVertexArrayAttrib(r.legendVao.get(), a);
    glVertexArrayAttribFormat(r.legendVao.get(), a, 2, GL_FLOAT, GL_FALSE, a * 2 * sizeof(float));
    glVertexArrayAttribBinding(r.legendVao.get(), a, 0);
  }
  gl::check("creating the renderer");
}

Renderer::~Renderer() {
  // The GL objects die with the context current, whatever was made current since (a window's context).
  try {
    impl_->context->makeCurrent();
  } catch (const GraphicsUnavailable&) {
    // The context itself is gone: its objects went with it.
  }
}

std::string Renderer::defaultShaderDirectory() {
  if (const char* env = std::getenv("MPSCAVE_SHADERS"); env && *env) return env;
  if (std::ifstream(std::string(MPSCAVE_SHADER_DIR) + "/common.glsl")) return MPSCAVE_SHADER_DIR;
  return "../share/mpscave/shaders";
}

const RenderSettings& Renderer::settings() const {
  return impl_->settings;
}

void Renderer::setWater(const TriangleMesh& mesh) {
  impl_->context->makeCurrent();  // a window's context may have been current since
  upload(mesh, impl_->waterMesh);
  impl_->haveWater = true;
}

void Renderer::setMovingMeshes(const std::vector<SceneMesh>& meshes) {
  impl_->context->makeCurrent();
  impl_->moving.resize(meshes.size());
  for (std::size_t k = 0; k < meshes.size(); ++k) {
    upload(meshes[k].mesh, impl_->moving[k]);
    impl_->moving[k].colour = meshes[k].colour;
  }
}

void Renderer::setSceneMeshes(const std::vector<SceneMesh>& meshes) {
  impl_->context->makeCurrent();
  impl_->meshes.clear();
  for (const auto& m : meshes) {
    GpuMesh g = upload(m.mesh);
    g.colour = m.colour;
    impl_->meshes.push_back(std::move(g));
  }
}

void Renderer::setParticles(const sim::Snapshot& s, const ParticleColouring& c) {
  Impl& r = *impl_;
  r.context->makeCurrent();
  const std::vector<float>* field = nullptr;
  if (c.field != "speed" && c.field != "type") {
    const auto it = s.fields.find(c.field);
    if (it == s.fields.end()) {
      std::string known = "speed, type";
      for (const auto& [name, values] : s.fields) known += ", " + name;
      throw std::invalid_argument("the snapshot has no particle field \"" + c.field + "\"; it has: " + known);
    }
    field = &it->second;
  }
  std::vector<float> data;
  data.reserve(s.size() * 4);
  r.particleBounds.setEmpty();
  float lo = INFINITY, hi = -INFINITY;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (c.fluidOnly && s.types[i] != sim::ParticleType::Fluid) continue;
    const float value = c.field == "speed"  ? s.velocities[i].norm()
                        : c.field == "type" ? static_cast<float>(s.types[i])
                                            : (*field)[i];
    data.insert(data.end(), {s.positions[i].x(), s.positions[i].y(), s.positions[i].z(), value});
    r.particleBounds.extend(s.positions[i]);
    lo = std::min(lo, value);
    hi = std::max(hi, value);
  }
  r.categorical = c.field == "type";
  if (r.categorical) {
    lo = 0.0f;
    hi = 2.0f;
  } else if (!c.autoRange) {
    lo = c.minimum;
    hi = c.maximum;
  }
  if (!(hi > lo)) hi = lo + 1.0f;
  r.rangeMin = lo;
  r.rangeMax = hi;
  r.particleDiameter = c.pointSize > 0 ? c.pointSize : static_cast<float>(s.l0 > 0 ? s.l0 : 0.01);
  if (!r.particleVao) {  // made once; later snapshots only replace the data
    r.particleVao = gl::vertexArray();
    r.particleVbo = gl::buffer();
    glVertexArrayVertexBuffer(r.particleVao.get(), 0, r.particleVbo.get(), 0, 4 * sizeof(float));
    glEnableVertexArrayAttrib(r.particleVao.get(), 0);
    glVertexArrayAttribFormat(r.particleVao.get(), 0, 3, GL_FLOAT, GL_FALSE, 0);
    glVertexArrayAttribBinding(r.particleVao.get(), 0, 0);
    glEnableVertexArrayAttrib(r.particleVao.get(), 1);
    glVertexArrayAttribFormat(r.particleVao.get(), 1, 1, GL_FLOAT, GL_FALSE, 3 * sizeof(float));
    glVertexArrayAttribBinding(r.particleVao.get(), 1, 0);
  }
  glNamedBufferData(r.particleVbo.get(), static_cast<GLsizeiptr>(data.size() * sizeof(float)), data.data(),
                    GL_STATIC_DRAW);
  r.particleCount = static_cast<GLsizei>(data.size() / 4);
  r.showParticles = true;
}

void Renderer::clearParticles() {
  impl_->showParticles = false;
}

std::pair<float, float> Renderer::particleRange() const {
  return {impl_->rangeMin, impl_->rangeMax};
}

void Renderer::drawFrame(const std::vector<View>& views, const std::vector<TargetSize>& sizes) {
  Impl& r = *impl_;
  r.context->makeCurrent();
  // Targets: one RGBA8 colour texture each, cleared.
  r.targets.resize(sizes.size());
  for (std::size_t t = 0; t < sizes.size(); ++t) {
    TargetBuffer& b = r.targets[t];
    if (b.width != sizes[t].width || b.height != sizes[t].height) {
      b.width = sizes[t].width;
      b.height = sizes[t].height;
      b.fbo = gl::framebuffer();
      b.colour = ViewBuffers::texture2d(GL_RGBA8, b.width, b.height);
      glNamedFramebufferTexture(b.fbo.get(), GL_COLOR_ATTACHMENT0, b.colour.get(), 0);
    }
    glBindFramebuffer(GL_FRAMEBUFFER, b.fbo.get());
    glViewport(0, 0, b.width, b.height);
    glClearColor(0, 0, 0, 1);
    glClear(GL_COLOR_BUFFER_BIT);
  }
  // Once per frame: the sun's shadow map.
  r.shadowPass();
  for (const View& v : views) {
    if (v.target < 0 || v.target >= static_cast<int>(sizes.size()))
      throw std::invalid_argument("view names target " + std::to_string(v.target) + " of " +
                                  std::to_string(sizes.size()));
    if (v.viewport.width <= 0 || v.viewport.height <= 0) continue;
    r.view.ensure(v.viewport.width, v.viewport.height, r.settings.samples);
    const Eigen::Vector3f eye = v.view.inverse().block<3, 1>(0, 3);
    r.opaquePass(v, eye);
    r.waterPass(v, eye);
    r.legendPass();
    r.presentPass(v, r.targets[static_cast<std::size_t>(v.target)]);
  }
  gl::check("rendering a frame");
}

std::vector<Image> Renderer::renderFrame(const std::vector<View>& views, const std::vector<TargetSize>& sizes) {
  drawFrame(views, sizes);
  Impl& r = *impl_;
  // Read back, rows top first.
  std::vector<Image> images;
  for (const TargetBuffer& b : r.targets) {
    Image img(b.width, b.height);
    std::vector<std::uint8_t> rows(img.rgba.size());
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glGetTextureImage(b.colour.get(), 0, GL_RGBA, GL_UNSIGNED_BYTE, static_cast<GLsizei>(rows.size()),
                      rows.data());
    const std::size_t stride = static_cast<std::size_t>(b.width) * 4;
    for (int y = 0; y < b.height; ++y)
      std::copy_n(&rows[static_cast<std::size_t>(b.height - 1 - y) * stride], stride, img.pixel(0, y));
    images.push_back(std::move(img));
  }
  return images;
}

void Renderer::renderFrameInto(const std::vector<View>& views, const std::vector<TargetSize>& sizes,
                               const std::vector<std::uint32_t>& textures) {
  if (textures.size() != sizes.size())
    throw std::invalid_argument("renderFrameInto: " + std::to_string(textures.size()) + " textures for " +
                                std::to_string(sizes.size()) + " targets");
  drawFrame(views, sizes);
  // On the GPU: the encoded targets into the textures (RGBA8 and SRGB8_ALPHA8 copy as the same bits).
  for (std::size_t t = 0; t < textures.size(); ++t) {
    const TargetBuffer& b = impl_->targets[t];
    glCopyImageSubData(b.colour.get(), GL_TEXTURE_2D, 0, 0, 0, 0, textures[t], GL_TEXTURE_2D, 0, 0, 0, 0, b.width,
                       b.height, 1);
  }
  gl::check("copying the frame into the textures");
}

}  // namespace mpscave::render
